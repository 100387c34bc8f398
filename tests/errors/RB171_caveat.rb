# only the passive role can move the state on (thesis §9.1.1), a warning
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept  # expect: RB171
  }

  switch {
    go when me == kicker and receiver.state == accept
    done when me == kicker and has_ball
    failed from * when failed
  }

  table {
    states:   go
    kicker:   standBy
    receiver: intercept
  }
}
