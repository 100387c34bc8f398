# The simple pass with a rule priority instead of a hand-made exclusion: a failure of
# aimAndPass in the tick the ball is kicked is then a failure, not a conflict
# (completeness proved; the SPIN export carries the priority). A variant of the shipped
# pass: its rules into failed, with 'priority 1' for 'and not ball_kicked'.

import "../../../behaviours/pass.rb"

behaviour pass_priority extends pass {
  switch {
    failed from preparing priority 1 when failed
    failed from intercept when failed
  }
}
