# a role set binds a role set of the inner commitment, member by member: not a single role
behaviour b {
  roles kicker, receivers[2]
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker
    done when succeeded(pass)
    failed from * when failed
  }

  table {
    states:    go
    kicker:    commit pass(kicker = kicker, receiver = receivers)  # expect: RB138
    receivers: commit pass(kicker = kicker, receiver = receivers)
  }
}

behaviour pass {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker
    done when succeeded(intercept)
    failed from * when failed
  }

  table {
    states:    go
    kicker:    standBy
    receiver:  intercept
  }
}
