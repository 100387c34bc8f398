# a byte that is not UTF-8 (Latin-1 e-acute in a comment)
behaviour b { # café  # expect: RB004
}
