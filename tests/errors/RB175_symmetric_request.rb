# a request rule the accepting robot can satisfy too: two robots may request in the
# same tick and never commit (relbeh check's progress property), a warning
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when ball_visible  # expect: RB175
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker and receiver.state == accept
    done when me == kicker and has_ball
    failed from * when failed
  }

  table {
    states:   go
    kicker:   aimAndPass(pass_target)
    receiver: intercept
  }
}
