# Seeded bug: the shipped pass without its tiebreak. Both robots switch to opposite
# end states in one tick and quit: agreement fails with no loss at all (7 ticks).

import "../../../behaviours/pass.rb"

behaviour no_tiebreak extends pass {
  tiebreak none
}
