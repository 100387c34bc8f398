# A state whose only rule is a barrier (no failure rule from it): the checker counts 190
# states at L = 0 without symmetry, the exported Promela model 145 (found by nest13b while
# cross-checking attack3; the same in the export before the 'any' barriers were added).
# tests/verify/test_v_spin.py keeps it as a strict xfail until the two agree.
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
