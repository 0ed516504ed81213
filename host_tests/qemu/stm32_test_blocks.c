/* SPDX-License-Identifier: Apache-2.0 */
/* stm32_test_blocks.c — RAM stand-ins for the STM32F405 register blocks in
 * the host tests of hal/stm32f405 (STM32_REGS_HOST_TEST): each peripheral
 * base address gets 1 KiB of zeroed RAM on first use. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "stm32f405_regs.h"

#define NBLK 64
static struct {
    uint32_t addr;
    uint32_t mem[256];
} s_blk[NBLK];
static int s_nblk;

void stm32_test_blocks_clear(void); /* zeroes every block in use */

volatile void *stm32_test_block(uint32_t addr)
{
    for (int i = 0; i < s_nblk; i++) {
        if (s_blk[i].addr == addr) return s_blk[i].mem;
    }
    if (s_nblk == NBLK) abort();
    s_blk[s_nblk].addr = addr;
    return s_blk[s_nblk++].mem;
}

void stm32_test_blocks_clear(void)
{
    for (int i = 0; i < s_nblk; i++) memset(s_blk[i].mem, 0, sizeof s_blk[i].mem);
}
