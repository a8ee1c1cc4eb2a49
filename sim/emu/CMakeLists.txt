# sim/emu
