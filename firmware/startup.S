/* Vector table of the test board: the initial stack pointer, the reset handler, and every
 * fault to fault_handler (which reports it over semihosting and stops the emulator). */
    .syntax unified
    .thumb
    .section .isr_vector, "a", %progbits
    .word _estack
    .word reset_handler
    .rept 14
    .word fault_handler
    .endr
