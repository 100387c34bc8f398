# The inner commitment the nested-cell fixtures (RB134-RB136) run: a two-role hand-over.
behaviour hand {
  roles giver, taker
  initiator giver

  setup {
    request when has_ball
    accept when giver.state == request
  }

  loop {
    go after accept
  }

  switch {
    go when me == giver and taker.state == accept
    done when me == taker and succeeded(intercept)
    failed from * when failed
  }

  table {
    states: go
    giver:  standBy
    taker:  intercept
  }
}
