# A barrier without repeatable phases, for SPIN's cross-check of the latch masks alone:
# the simple pass in which the receiver reports done only once both robots' primitives
# of the intercept state (the kicker's standBy, the receiver's intercept) succeeded.
# A variant of the shipped pass. A latch stays set while the state lasts, so a failure
# after it would hold with the barrier: a failure wins by priority.

import "../../../behaviours/pass.rb"

behaviour pass_barrier extends pass {
  switch {
    done from intercept when me == receiver and all succeeded
    failed from preparing when failed and not ball_kicked
    failed from intercept priority 1 when failed
  }
}
