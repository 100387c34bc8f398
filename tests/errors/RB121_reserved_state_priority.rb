# a loop state named like a keyword: priority orders the rules leaving a state
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
    priority after go  # expect: RB121 choose another name
  }

  switch {
    go when me == kicker and receiver.state == accept
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go
    kicker:   standBy
    receiver: intercept
  }
}
