# two policies for one player role
individual defender {
  standBy
}

individual defender {  # expect: RB120
  goHome
}
