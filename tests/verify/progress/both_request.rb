# Seeded bug for progress (docs/verification.md): FirstHome's request rule tests a
# predicate every robot may see at once (`ball_visible`, where the thesis has the
# exclusive `has_ball`), and its accept rule does not exclude the requester. Both
# robots request in the same tick, neither accepts while requesting, both requests
# expire together, and with the same timers they request together again, for ever.

import "../../../behaviours/firsthome.rb"

behaviour both_request extends firsthome {
  setup {
    request when ball_visible
  }
}
