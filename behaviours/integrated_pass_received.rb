# The integrated pass with the simple pass's done rule: the commitment lasts until the
# receiver has the ball. Not in the thesis. Table 6.4 ends the integrated pass (done)
# as soon as the receiver's behaviour is intercept, i.e. right after the kick; the
# receiver's individual policy then takes over and rarely goes for the ball, so in
# simulation the integrated pass almost never ends with the ball received
# (docs/results/integrated_pass). Table 6.2's rule for the simple pass, done when
# intercept succeeded, keeps both robots committed until the ball arrives.
# Compare: docs/results/integrated_pass_received.

import "integrated_pass.rb"

behaviour integrated_pass_received extends integrated_pass {
  doc "Integrated pass that stays committed until the receiver has the ball (Table 6.2's done rule)"

  switch {
    # Table 6.2 instead of Table 6.4: receiver, intercept behaviour done with success
    done from intercept when me == receiver and succeeded(intercept)
  }
}
