# Seeded bug: a missing reaction. The shipped FirstHome without its tie rules (the
# thesis' rules plus a tiebreak): when both agents get home in the same tick, each sees
# the other in the parallel state, neither ahead nor behind, and no rule reacts
# (completeness fails).

import "../../../behaviours/firsthome.rb"
use firsthome

behaviour missing_reaction extends firsthome {
  switch {
    # Table 6.6: done for agent1 in waiting2, for agent2 in waiting1, goHome succeeded
    done from waiting2 when me == agent1 and succeeded(goHome)
    done from waiting1 when me == agent2 and succeeded(goHome)
  }
}
