# Example for docs/verification.md (phantom): the preparing rule lost its
# `me == kicker`, so the receiver starts the Loop on its own, before the kicker has
# heard the accept (and even if the kicker's request has expired).

import "../../../behaviours/pass.rb"

behaviour phantom extends pass {
  switch {
    # the role test is gone: the receiver, still in accept, may take this rule too
    preparing when receiver.state == accept
  }
}
