/* STM32F446RE: 512 KiB flash at 0x08000000 (sectors 0-3 16 KiB, 4 64 KiB, 5-7 128 KiB),
   128 KiB SRAM (SRAM1 112 KiB + SRAM2 16 KiB, contiguous) at 0x20000000.
   FLASH is sectors 0-5 only: sectors 6 and 7 hold the A/B model slots
   (src/boards/stm32/flash.rs), which the image must never reach. The product budget of
   64 KiB is met by the size-optimised release build and measured, not imposed here. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 256K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
