/* The AN386's interrupts all use cortex-m-rt's DefaultHandler (see src/vectors.rs). */
