# an individual policy that lists nothing
individual defender {  # expect: RB169
}
