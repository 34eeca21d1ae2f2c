/* vectors.S: the firmware's goal requests, tests/firmware/vectors/requests.bin as committed
 * (records of a u32 little-endian length and the request bytes), included when assembling
 * (run.sh passes the folder with -Wa,-I). */
    .section .rodata.requests, "a"
    .balign 4
    .global lingo_requests
    .global lingo_requests_end
lingo_requests:
    .incbin "requests.bin"
lingo_requests_end:

    .section .note.GNU-stack, "", %progbits
