# commitments nested in a cycle: ping runs pong, which runs ping
behaviour ping {
  roles a, b
  initiator a

  setup {
    request when has_ball
    accept when a.state == request
  }

  loop {
    play after accept
  }

  switch {
    play when me == a and b.state == accept
    done from play when succeeded(pong)
    failed from * when failed
  }

  table {
    states: play
    a:      commit pong(a = a, b = b)  # expect: RB137
    b:      commit pong(a = a, b = b)
  }
}

behaviour pong {
  roles a, b
  initiator a

  setup {
    request when has_ball
    accept when a.state == request
  }

  loop {
    play after accept
  }

  switch {
    play when me == a and b.state == accept
    done from play when succeeded(ping)
    failed from * when failed
  }

  table {
    states: play
    a:      commit ping(a = a, b = b)  # expect: RB137
    b:      commit ping(a = a, b = b)
  }
}
