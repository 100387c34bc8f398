# Seeded bug: attack3 without the priority on done. A receiver that latched its
# success and then lost the ball has both 'any receivers.succeeded(receive)' and
# 'all receivers.failed(receive)' true at once: a conflict (completeness, RB601).
import "../../../behaviours/attack3.rb"
use attack

behaviour attack3_conflict extends attack3 {
  switch {
    done from intercept when any receivers.succeeded(receive)
  }
}
