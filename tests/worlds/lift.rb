# Two porters lift a box together: a behaviour in its own vocabulary (no soccer), for
# the scripted-world and plug-in tests. The one who sees the box asks; both lift; the
# one who holds it first waits for the other; any failure ends it.

vocabulary porters {
  player_roles porter

  predicate box_seen reads box.seen "the robot sees the box"
  predicate holding reads self.holding "the robot holds its end of the box"
  quantity load: number reads box.load "the weight on the robot's side"
  heuristic helper: robot "the porter nearest the box"

  primitive lift "lift the robot's end of the box"
  primitive hold passive "keep holding, do not move"
  primitive idle passive "do nothing"
}

behaviour lift_box {
  doc "two porters lift one box"
  roles left, right
  initiator left

  setup {
    request when box_seen
    accept when left.state == request
  }

  loop {
    lifting after accept
    waiting after lifting
  }

  switch {
    lifting when me == left and right.state == accept
    waiting when succeeded(lift)
    done from waiting when holding and left.state == waiting and right.state == waiting
    failed from * when failed
  }

  table {
    states: lifting, waiting
    left:   lift,    hold
    right:  lift,    hold
  }
}

individual porter {
  idle
}
