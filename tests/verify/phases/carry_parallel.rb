# Seeded bug: lowering only after carrying. One robot rests while the other, in the same
# tick, starts lowering: resting and lowering are then neither ahead nor behind each
# other, and no rule reacts (completeness: a missing reaction, RB601). The shipped file
# declares 'lowering after carrying, resting'.

import "../../../behaviours/carry.rb"
use carry

behaviour carry_parallel extends carry {
  loop {
    lowering after carrying
  }
}
