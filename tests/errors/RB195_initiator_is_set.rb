# the initiator is a role set: one robot sends the request
behaviour b {
  roles kickers[2], receiver
  initiator kickers  # expect: RB195
  setup {
    request when has_ball
    accept when any kickers.state == request
  }
  loop {
    go after accept
  }
  switch {
    go when me == kickers and receiver.state == accept
    done when me == receiver and succeeded(intercept)
    failed from * when failed
  }
  table {
    states:   go
    kickers:  standBy
    receiver: intercept
  }
}
