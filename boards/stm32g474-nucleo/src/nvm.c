/* SPDX-License-Identifier: MIT */
/*
 * hal_nvm.h: 256 words in two flash regions of 128 words (256 bytes), one per parameter bank,
 * at 0x0807E000 and 0x0807F000: 4 kB apart, so each lies in a page of its own whether the part
 * runs dual-bank (FLASH_OPTR.DBANK = 1, the factory setting: 2 kB pages, bank 2 pages 124 and
 * 126) or single-bank (DBANK = 0: 4 kB pages 126 and 127). Erasing one bank's page never
 * touches the other (the two-bank rule of nvm_block.h). The linker script keeps the last 8 kB
 * of flash out of the image.
 *
 * Reads come from a RAM image loaded at boot (boards/common's nvm_image.c, which defines the
 * hal_nvm_* functions). A write updates the image, then for each region it touches
 * nvm_image_port_rewrite below erases the page and programs the region back (RM0440 3.3.7 page erase: PER, PNB,
 * BKER, STRT; 3.3.8 programming: PG set, two 32-bit words written to one 8-byte-aligned double
 * word, wait for BSY = 0, check EOP and the error flags). In dual-bank mode the code runs from
 * bank 1 while bank 2 is erased (read-while-write); in single-bank mode the CPU stalls for the
 * page erase (about 22 ms, the data sheet's tERASE), which delays the control interrupt.
 */
#include "board_common/nvm_image.h"
#include "board_g474/board.h"
#include "board_g474/g474_regs.h"

#define NVM_BANK2_BASE UINT32_C(0x08040000)
#define NVM_SPINS INT32_C(2000000)

static const uint32_t k_region_addr[NVM_IMAGE_REGIONS] = {UINT32_C(0x0807E000), UINT32_C(0x0807F000)};

void nvm_image_port_load(int32_t region, uint16_t *words, int32_t n_words)
{
    for (int32_t i = 0; i + 1 < n_words; i += 2) {
        const uint32_t w = G4_REG(k_region_addr[region] + 2u * (uint32_t)i); /* little-endian halves */
        words[i] = (uint16_t)(w & 0xFFFFu);
        words[i + 1] = (uint16_t)(w >> 16);
    }
}

static bool flash_wait(void)
{
    for (int32_t i = 0; i < NVM_SPINS; ++i) {
        if ((G4_REG(FLASH_R_BASE + FLASH_SR_OFS) & FLASH_SR_BSY) == 0u) {
            break;
        }
    }
    const uint32_t sr = G4_REG(FLASH_R_BASE + FLASH_SR_OFS);
    G4_REG(FLASH_R_BASE + FLASH_SR_OFS) = sr & (FLASH_SR_ERRORS | FLASH_SR_EOP); /* write 1 clears */
    return (sr & (FLASH_SR_BSY | FLASH_SR_ERRORS)) == 0u;
}

static bool flash_erase_page(uint32_t addr)
{
    uint32_t cr = FLASH_CR_PER;
    if ((G4_REG(FLASH_R_BASE + FLASH_OPTR_OFS) & FLASH_OPTR_DBANK) != 0u) {
        cr |= FLASH_CR_BKER | (((addr - NVM_BANK2_BASE) / UINT32_C(2048)) << FLASH_CR_PNB_SHIFT);
    } else {
        cr |= ((addr - FLASH_MEM_BASE) / UINT32_C(4096)) << FLASH_CR_PNB_SHIFT;
    }
    G4_REG(FLASH_R_BASE + FLASH_CR_OFS) = cr;
    G4_REG(FLASH_R_BASE + FLASH_CR_OFS) = cr | FLASH_CR_STRT;
    const bool ok = flash_wait();
    G4_REG(FLASH_R_BASE + FLASH_CR_OFS) = 0u;
    return ok;
}

static bool flash_program_region(int32_t r, const uint16_t *w, int32_t n_words)
{
    bool ok = true;
    G4_REG(FLASH_R_BASE + FLASH_CR_OFS) = FLASH_CR_PG;
    for (int32_t i = 0; i + 3 < n_words && ok; i += 4) {
        const uint32_t lo = (uint32_t)w[i] | ((uint32_t)w[i + 1] << 16);
        const uint32_t hi = (uint32_t)w[i + 2] | ((uint32_t)w[i + 3] << 16);
        const uint32_t a = k_region_addr[r] + 2u * (uint32_t)i;
        G4_REG(a) = lo;
        G4_REG(a + 4u) = hi;
        ok = flash_wait();
    }
    G4_REG(FLASH_R_BASE + FLASH_CR_OFS) = 0u;
    return ok;
}

static bool flash_rewrite_region(int32_t r, const uint16_t *w, int32_t n_words)
{
    if ((G4_REG(FLASH_R_BASE + FLASH_CR_OFS) & FLASH_CR_LOCK) != 0u) {
        G4_REG(FLASH_R_BASE + FLASH_KEYR_OFS) = FLASH_KEY1;
        G4_REG(FLASH_R_BASE + FLASH_KEYR_OFS) = FLASH_KEY2;
    }
    (void)flash_wait(); /* clear stale flags: PGSERR would refuse the next operation */
    bool ok = flash_erase_page(k_region_addr[r]);
    board_watchdog_kick();
    if (ok) {
        ok = flash_program_region(r, w, n_words);
    }
    G4_REG(FLASH_R_BASE + FLASH_CR_OFS) = FLASH_CR_LOCK;
    /* RM0440 3.3.4: the data cache may hold the page's old contents: reset it (DCEN = 0) */
    const uint32_t acr = G4_REG(FLASH_R_BASE + FLASH_ACR_OFS);
    G4_REG(FLASH_R_BASE + FLASH_ACR_OFS) = acr & ~FLASH_ACR_DCEN;
    G4_REG(FLASH_R_BASE + FLASH_ACR_OFS) = (acr & ~FLASH_ACR_DCEN) | FLASH_ACR_DCRST;
    G4_REG(FLASH_R_BASE + FLASH_ACR_OFS) = acr & ~FLASH_ACR_DCRST;
    return ok;
}

void board_nvm_init(void)
{
    nvm_image_init();
}

bool nvm_image_port_rewrite(int32_t region, uint16_t *words, int32_t n_words)
{
    board_watchdog_kick();
    const bool ok = flash_rewrite_region(region, words, n_words);
    nvm_image_port_load(region, words, n_words); /* the image follows what the flash now holds */
    board_watchdog_kick();
    return ok;
}
