# A role set's row running a nested commitment (issue 13; docs/protocol.md "Nested
# commitments"): the outer's set `mates[2]` binds the inner's set `runners[2]` member by
# member, so mates[k] plays runners[k]. Checked here compositionally (the bound spread on
# its own, the squad with the cell as a primitive) and run in
# tests/runtime/test_rt_nested_sets.py.

behaviour spread {
  doc "A leader sends two runners out; done once both got where they went"
  roles leader, runners[2]
  initiator leader

  setup {
    request when has_ball
    accept when leader.state == request
  }

  loop {
    run after accept
  }

  switch {
    run when me == leader and all runners.state == accept
    # a barrier over the set: every runner succeeded (a late failure loses to it)
    done from run priority 1 when all runners.succeeded(intercept)
    failed from run when failed
  }

  tiebreak failed

  table {
    states:  run
    leader:  standBy
    runners: intercept
  }
}

behaviour squad {
  doc "A lead and two mates: the mates spread out (an inner spread), then the lead passes"
  roles lead, mates[2]
  initiator lead

  setup {
    request when player_role == defender and has_ball
    accept when lead.state == request and player_role == attacker
  }

  loop {
    open after accept
    finish after open
  }

  switch {
    open when me == lead and all mates.state == accept
    finish from open when succeeded(spread)
    done from finish when me == lead and succeeded(aimAndPass)
    # a spread that failed (or never formed) fails the squad
    failed from open, finish when failed
  }

  tiebreak failed

  table {
    states: open,                                          finish
    lead:   commit spread(leader = lead, runners = mates), aimAndPass(pass_target)
    mates:  commit spread(leader = lead, runners = mates), standBy
  }
}
