# a state declared only with 'again'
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
    back again after shoot  # expect: RB172 declare 'back after ...' first
  }

  switch {
    go when me == kicker and receiver.state == accept
    shoot when me == kicker and has_ball
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }

  table {
    states:   go, shoot
    kicker:   standBy, standBy
    receiver: intercept, intercept
  }
}
