# Seeded bug in the inner commitment: the give-and-go whose cells run the pass without
# its tiebreak (tests/verify/bugs/no_tiebreak.rb). The outer still proves (it does not
# depend on how the pass ends); the bound inner check finds the disagreement.
import "../../../behaviours/give_and_go.rb"
import "../bugs/no_tiebreak.rb"

behaviour gg_inner_bug extends give_and_go {
  table {
    states: out,                                          back
    a:      commit no_tiebreak(kicker = a, receiver = b), commit no_tiebreak(kicker = b, receiver = a)
    b:      commit no_tiebreak(kicker = a, receiver = b), commit no_tiebreak(kicker = b, receiver = a)
  }
  switch {
    back from out when succeeded(no_tiebreak)
    done from back when succeeded(no_tiebreak)
  }
}
