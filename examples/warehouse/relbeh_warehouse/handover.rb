# The warehouse hand-over: the picker fetches the item, the packer waits at the dock,
# the picker delivers it there, the packer takes it. A vocabulary of its own.

vocabulary warehouse {
  player_roles picker, packer

  predicate order_open reads order.open "an order waits to be picked"
  predicate holding reads self.holding "the robot carries the item"
  predicate at_dock reads self.at_dock "the robot is at the packing dock"
  predicate item_handed "the item has been handed over (the world knows)"
  quantity aisle_x: length reads self.x "position along the aisle"

  primitive fetch "drive to the item's shelf and pick it up"
  primitive deliver "drive to the dock and put the item down"
  primitive park "drive to the dock and wait there"
  primitive receive "take the item once it is put down at the dock"
  primitive rest passive "stand still"
}

behaviour handover {
  doc "the picker brings the item to the packer at the dock"
  roles picker, packer
  initiator picker

  setup {
    request when order_open and player_role == picker
    accept when picker.state == request and player_role == packer
  }

  loop {
    fetching after accept
    meeting after fetching
  }

  switch {
    fetching when me == picker and packer.state == accept
    meeting when me == picker and succeeded(fetch)
    done from meeting when me == packer and succeeded(receive) and item_handed
    failed from * when failed
  }

  table {
    states: fetching, meeting
    picker: fetch,    deliver
    packer: park,     receive
  }
}

individual picker {
  rest
}

individual packer {
  rest
}
