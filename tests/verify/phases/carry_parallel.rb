# Seeded bug: lowering only after carrying. One robot rests while the other, in the same
# tick, starts lowering: resting and lowering are then neither ahead nor behind each
# other, and no rule reacts (completeness: a missing reaction, RB601). The shipped file
# declares 'lowering after carrying, resting'.
vocabulary carry extends soccer {
  predicate leads reads self.leads "this robot takes the front end and starts the carry"
  predicate tired reads self.tired "this robot needs a rest"
  predicate rested reads self.rested "this robot has rested enough to go on"
  predicate load_at_goal reads load.at_goal "the load is at its goal"
  symbol load_goal = point(3, 0)
  primitive lift "grip and lift my end of the load"
  primitive carryTo(target: point) "walk with my end of the load towards a point"
  primitive putDown "lower my end of the load to the ground"
  primitive hold passive "hold my end of the load still"
}

behaviour carry_parallel {
  doc "Two robots carry a load to a goal, resting as often as either needs"
  roles front, back
  initiator front

  setup {
    request when leads and not load_at_goal
    accept when front.state == request and not leads
  }

  loop {
    lifting after accept
    carrying after lifting
    resting after carrying
    carrying again after resting
    lowering after carrying
  }

  switch {
    lifting when me == front and back.state == accept
    # a barrier: nobody walks off before both ends are up
    carrying from lifting when all succeeded(lift)
    resting when tired
    # the back edge: a new phase; both must have rested
    carrying from resting when all rested
    # arriving beats resting when both hold in one tick
    lowering priority 1 when load_at_goal
    # a barrier: done once both ends are on the ground
    done from lowering when all succeeded(putDown)
    # a failure wins over every other rule
    failed from * priority 2 when failed
  }

  # a putDown failing in the tick the partner's barrier completes: the load is down at
  # the goal for the partner, so done wins
  tiebreak done

  table {
    states: lifting, carrying,           resting, lowering
    front:  lift,    carryTo(load_goal), hold,    putDown
    back:   lift,    carryTo(load_goal), hold,    putDown
  }
}
