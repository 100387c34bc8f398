# '&' is not an operator; the language says 'and'
behaviour b {
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball & on_own_half  # expect: RB002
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
