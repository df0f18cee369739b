/* QEMU mps2-an386 (Cortex-M4F): 4 MiB SSRAM1 at 0 holds the image (QEMU loads the ELF
   there, it plays the flash), 4 MiB SSRAM2/3 at 0x20000000 is the RAM. Test images
   carry their vectors in "flash"; the product budgets (64 KiB / 16 KiB) are measured by
   `cargo xtask fw bench`, not imposed here. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The board's test input (the EMG vector the image plays) in its own output section
   after .rodata, so that `cargo xtask fw bench` can leave it out of the flash budget. */
