# expect: RB006  (a file of comments only declares nothing)
