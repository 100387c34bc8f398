# A three-role commitment for the runtime's N-ary tests: the thesis stops at two
# agents (§9.1.2); the engine's roles, synchronisation variables and addressing do not.

behaviour trio {
  roles lead, a, b
  initiator lead

  setup {
    request when has_ball
    accept when lead.state == request and not has_ball
  }

  loop {
    go after accept
    finish after go
  }

  switch {
    go when me == lead and a.state == accept and b.state == accept
    finish from go when me == b and succeeded
    done from finish when me == a and succeeded
    failed from * when failed
  }

  table {
    states: go,        finish
    lead:   standBy,   standBy
    a:      standBy,   intercept
    b:      intercept, standBy
  }
}
