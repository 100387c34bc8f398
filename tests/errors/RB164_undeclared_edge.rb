# a switch from a state the target is not declared after
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
    shoot after go
  }

  switch {
    go when me == kicker and receiver.state == accept
    shoot when me == kicker and has_ball
    go from shoot when has_ball  # expect: RB164 declare 'go again after shoot'
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go, shoot
    kicker:   standBy, standBy
    receiver: intercept, intercept
  }
}
