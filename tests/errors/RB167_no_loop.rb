# a behaviour without loop states
behaviour b {  # expect: RB167
  roles kicker, receiver
  initiator kicker

  setup {
    request when has_ball
    accept when kicker.state == request
  }

  switch {
    failed from * when failed
  }
}
