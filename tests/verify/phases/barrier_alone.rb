# A state whose only rule is a barrier (no failure rule from it). The Promela export
# used to skip a decision whose only reaction is "none", but here that reaction keeps
# my latch while the partner's is not heard yet: SPIN dropped it (145 states at L = 0
# without symmetry, for the checker's 190). tests/verify/test_v_spin.py cross-checks it.
behaviour barrier_alone {
  roles k, r
  initiator k
  setup {
    request when has_ball
    accept when k.state == request
  }
  loop {
    pos after accept
    fin after pos
  }
  switch {
    pos when me == k and r.state == accept
    fin from pos when all succeeded(intercept)
    done from fin when succeeded(intercept)
    failed from fin when failed
  }
  tiebreak done
  table {
    states: pos,       fin
    k:      intercept, standBy
    r:      intercept, intercept
  }
}
