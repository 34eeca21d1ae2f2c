/* One layout for both boards the images run on: QEMU mps2-an386 (Cortex-M4F: 4 MiB of code
   memory at 0, 4 MiB of data memory at 0x20000000), where tests/firmware/run.sh runs the
   vectors, and QEMU netduinoplus2 (STM32F405, Cortex-M4F: 1 MiB of flash at 0x08000000, aliased
   at 0, and 128 KiB of SRAM at 0x20000000), where the serving image runs. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 1M
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
