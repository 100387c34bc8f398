"""relbeh-warehouse: an example relbeh plug-in (docs/plugins.md).

Two robots on a warehouse aisle hand an item over: the picker fetches it from a shelf,
the packer waits at the dock, the picker delivers. :mod:`relbeh_warehouse.aisle` is the
world (positions on the aisle, an order, the item), :mod:`relbeh_warehouse.primitives`
its primitives, ``handover.rb`` the behaviour in its own vocabulary.
"""

from pathlib import Path

#: the behaviour file shipped with the package
HANDOVER = Path(__file__).with_name("handover.rb")
