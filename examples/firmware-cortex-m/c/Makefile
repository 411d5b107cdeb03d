# C firmware for the Cortex-M4F (QEMU mps2-an386), linking the tendon C ABI built for it:
#   cargo build --release -p tendon-capi --no-default-features --features single,small --target thumbv7em-none-eabihf
#   make TENDON_LIB=<workspace>/target/thumbv7em-none-eabihf/release/libtendon.a
#   qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -semihosting-config enable=on,target=native -kernel tendon-firmware-c.elf
# ROOT: the tendon repository (copied elsewhere, set ROOT, or TENDON_INCLUDE and TENDON_LIB).
ROOT ?= ../../..
TENDON_LIB ?= $(ROOT)/target/thumbv7em-none-eabihf/release/libtendon.a
TENDON_INCLUDE ?= $(ROOT)/capi/include
OUT ?= tendon-firmware-c.elf
CONTROLLER ?= tendon-controller.elf
WORK_BOUND ?= tendon-work-bound.elf
CC = arm-none-eabi-gcc
# TENDON_SINGLE and TENDON_SMALL: the library's build (single precision, the small capacity).
CFLAGS = -std=c11 -O2 -Wall -Wextra -Werror -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -I$(TENDON_INCLUDE) -DTENDON_SINGLE -DTENDON_SMALL
LDFLAGS = -T mps2-an386.ld --specs=rdimon.specs -nostartfiles -Wl,--gc-sections -Wl,--no-warn-rwx-segments

all: $(OUT) $(CONTROLLER)

$(OUT): startup.c main.c mps2-an386.ld $(TENDON_LIB)
	$(CC) $(CFLAGS) $(LDFLAGS) startup.c main.c $(TENDON_LIB) -lm -o $@

# The closed-loop FES controller (controller.c).
$(CONTROLLER): startup.c controller.c mps2-an386.ld $(TENDON_LIB)
	$(CC) $(CFLAGS) $(LDFLAGS) startup.c controller.c $(TENDON_LIB) -lm -o $@

# What a step costs against its work (work_bound.c; run under QEMU with -icount shift=0;
# not part of `all`: make WORK_BOUND=<path> <path>).
$(WORK_BOUND): startup.c work_bound.c mps2-an386.ld $(TENDON_LIB)
	$(CC) $(CFLAGS) $(LDFLAGS) startup.c work_bound.c $(TENDON_LIB) -lm -o $@

.PHONY: all clean
clean:
	rm -f $(OUT) $(CONTROLLER) $(WORK_BOUND)
