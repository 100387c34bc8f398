# A role set of one to two helpers, without barriers (so that the Promela export takes
# it): the lead starts once every present helper accepted, a helper's success ends it.
# tests/verify/test_v_rolesets.py checks it at both sizes, and against SPIN.
behaviour squad {
  roles lead, helpers[1..2]
  initiator lead

  setup {
    request when has_ball
    accept when lead.state == request and not has_ball
  }

  loop {
    go after accept
  }

  switch {
    go when me == lead and all helpers.state == accept
    done from go when me == helpers and succeeded
    failed from * when failed
  }

  tiebreak failed

  table {
    states:  go
    lead:    standBy
    helpers: intercept
  }
}
