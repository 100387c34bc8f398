# The thesis' simple pass exactly as first shipped (Tables 6.1, 6.2): a conflict between
# the intercept and failed rules, and a done/failed split with no loss. Written as a
# variant of the shipped pass, undoing the two fixes `relbeh check` asked for.

import "../../../behaviours/pass.rb"

behaviour thesis_pass extends pass {
  switch {
    # Table 6.2: any behaviour failure
    failed from * when failed
  }

  tiebreak none
}
