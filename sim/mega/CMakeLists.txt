# sim/mega
