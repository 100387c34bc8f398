# Seeded bug: contact.timeout = 0.7s is too short for contact.repeat = 0.4s and one
# loss: two keep-alives apart is 0.8s of silence, so a robot loses contact with a
# partner that is still there (spurious fails at L = 1, holds at L = 0).

import "../../../behaviours/pass.rb"

behaviour timeout_short extends pass {
  params {
    contact.timeout = 0.7s
  }
}
