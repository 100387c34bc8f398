# quartet.rb with short timers: a four-robot model small enough for a SPIN cross-check
# in seconds (tests/verify/test_v_spin.py: acceptors hear their fellows in every order).
behaviour quartet_quick {
  roles lead, a, b, c
  initiator lead
  params {
    contact.repeat = 0.2s
    contact.timeout = 0.6s
    repeat.max = 1
    request.timeout = 0.6s
  }
  setup {
    request when has_ball
    accept when lead.state == request and not has_ball
  }
  loop {
    go after accept
  }
  switch {
    go when me == lead and a.state == accept and b.state == accept and c.state == accept
    done from go when me == a and succeeded
    failed from * when failed
  }
  tiebreak failed
  table {
    states: go
    lead: standBy
    a: intercept
    b: standBy
    c: standBy
  }
}
