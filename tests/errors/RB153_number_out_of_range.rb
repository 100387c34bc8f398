# a number that reads as infinity: refused when compiled, never in the IR
behaviour b {
  roles kicker, receiver
  initiator kicker

  params {
    contact.timeout = 1e400s  # expect: RB153 help: write it in a larger unit
  }

  setup {
    request when has_ball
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
