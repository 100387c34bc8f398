# 'behavior' (American spelling) is not a keyword
behavior b {  # expect: RB001
}
