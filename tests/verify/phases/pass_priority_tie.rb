# Seeded bug: two overlapping rules of the same priority. The kick and a failure in one
# tick are still a conflict (completeness, RB601): a priority orders only different
# levels. A variant of pass_priority.rb with the intercept rule at priority 1 too.

import "pass_priority.rb"

behaviour pass_priority_tie extends pass_priority {
  switch {
    intercept priority 1 when me == kicker and behaviour == aimAndPass and ball_kicked
  }
}
