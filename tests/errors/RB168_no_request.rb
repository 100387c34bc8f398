# a behaviour without a request rule
behaviour b {  # expect: RB168
  roles kicker, receiver
  initiator kicker

  setup {
    accept when kicker.state == request
  }

  loop {
    go after accept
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
