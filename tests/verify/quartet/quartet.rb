# A four-role commitment (bench/verify.py's four-role target; the symmetry tests).
behaviour quartet {
  roles lead, a, b, c
  initiator lead
  setup {
    request when has_ball
    accept when lead.state == request and not has_ball
  }
  loop {
    go after accept
  }
  switch {
    go when me == lead and a.state == accept and b.state == accept and c.state == accept
    done from go when me == a and succeeded
    failed from * when failed
  }
  tiebreak failed
  table {
    states: go
    lead: standBy
    a: intercept
    b: standBy
    c: standBy
  }
}
