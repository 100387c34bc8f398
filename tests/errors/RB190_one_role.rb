# a commitment of one role
behaviour b {
  roles kicker  # expect: RB190
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == kicker and has_ball
    done when me == kicker and succeeded(intercept)
    failed from * when failed
  }

  table {
    states: go
    kicker: intercept
  }
}
