# Seeded bug: attack3 with member-local ends instead of quantifiers and no tiebreak.
# One receiver's receive succeeds while the other's fails: they end in different end
# states (agreement, RB605). The quantifiers 'any'/'all' over the set are the fix.
import "../../../behaviours/attack3.rb"
use attack

behaviour attack3_local extends attack3 {
  switch {
    done from intercept when me == receivers and succeeded(receive)
    failed from intercept when me == receivers and failed(receive)
  }

  tiebreak none
}
