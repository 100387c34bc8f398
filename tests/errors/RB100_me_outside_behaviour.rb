# 'me' only exists inside a behaviour
individual defender {
  standBy when me == kicker  # expect: RB100
}
