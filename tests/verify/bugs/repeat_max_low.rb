# Seeded bug: repeat.max = 1 is too low for a loss budget of 2: the switch message and
# its single resend can both be lost, so an end switch never reaches the partner
# through its resend burst (inform fails at L = 2, holds at L = 1).

import "../../../behaviours/pass.rb"

behaviour repeat_max_low extends pass {
  params {
    repeat.max = 1
  }
}
