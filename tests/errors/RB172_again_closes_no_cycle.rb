# an 'again' edge between parallel branches: it closes no cycle
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
    shoot | wait after go
    shoot again after wait  # expect: RB172 write 'shoot after go, wait'
  }

  switch {
    go when me == kicker and receiver.state == accept
    shoot when me == kicker and has_ball
    wait when me == receiver and has_ball
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go, shoot, wait
    kicker:   standBy, standBy, standBy
    receiver: intercept, intercept, intercept
  }
}
