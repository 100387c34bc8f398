# Seeded bug: a barrier nobody can complete. The back end only holds while the front
# puts the load down, so 'all succeeded(putDown)' never holds for it and done is never
# entered (reachability, RB603). A variant of the shipped carry: one table cell.

import "../../../behaviours/carry.rb"
use carry

behaviour carry_barrier_never extends carry {
  table {
    states: lowering
    back:   hold
  }
}
