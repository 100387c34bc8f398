# Seeded bug: the give-and-go without its tiebreak. The outer reads each pass's outcome
# as a primitive's, free per robot and per tick, so the checker finds one robot ending
# the attack done while the other's pass fails (docs/verification.md, "Nested
# commitments").
import "../../../behaviours/give_and_go.rb"
import "../../../behaviours/pass.rb"

behaviour gg_no_tiebreak extends give_and_go {
  tiebreak none
}
