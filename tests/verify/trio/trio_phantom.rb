# Seeded bug (three roles): the go rule lost its `me == lead`. An acceptor that has
# heard the other acceptor's accept sees both roles in accept and starts the Loop on
# its own, before the initiator has heard every accept: a phantom commitment (RB607)
# that only a team of three can produce.

import "trio_tiebreak.rb"

behaviour trio_phantom extends trio_tiebreak {
  switch {
    go when a.state == accept and b.state == accept
  }
}
