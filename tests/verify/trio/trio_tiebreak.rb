# The three-role fixture (tests/runtime/trio.rb) with the fix `relbeh check` asks for:
# with no loss, a finishes done while lead and b fail in the same tick (RB605); the
# tiebreak makes failed win.

import "../../runtime/trio.rb"

behaviour trio_tiebreak extends trio {
  tiebreak failed
}
