# the behaviour's closing brace is missing
behaviour b {
  roles kicker, receiver
  initiator kicker  # expect: RB003
