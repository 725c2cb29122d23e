/* Memory map of the MPS2 AN500 board (Cortex-M7) as QEMU's mps2-an500 emulates it: code in
 * ZBT SSRAM1 at 0x00000000 (used as flash here, the vector table first), data and stack in
 * ZBT SSRAM2/3 at 0x20000000. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(reset_handler)

SECTIONS
{
    .text :
    {
        KEEP(*(.isr_vector))
        *(.text*)
        *(.rodata*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx :
    {
        *(.ARM.exidx*)
    } > FLASH

    .data :
    {
        . = ALIGN(8);
        _sdata = .;
        *(.data*)
        . = ALIGN(8);
        _edata = .;
    } > RAM AT > FLASH
    _sidata = LOADADDR(.data);

    .bss (NOLOAD) :
    {
        . = ALIGN(8);
        _sbss = .;
        *(.bss*)
        *(COMMON)
        . = ALIGN(8);
        _ebss = .;
    } > RAM

    /* the heap (newlib's sbrk, for snprintf) starts here; the stack grows down from the top */
    end = .;
    _estack = ORIGIN(RAM) + LENGTH(RAM);
}
