# The fixed three-role commitment with an accept rule the world decides (the ball must
# be in sight): acceptors answer late or not at all, so the runtime conformance test
# also sees late joins, expired requests and roles filled one by one.

import "trio_tiebreak.rb"

behaviour trio_hesitant extends trio_tiebreak {
  setup {
    accept when lead.state == request and not has_ball and ball_visible
  }
}
