# SPDX-License-Identifier: MIT
# Cortex-M4F (STM32G474, QEMU mps2-an386): single-precision FPU, hard-float ABI.
set(SERVO_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
