/* SPDX-License-Identifier: MIT */
/*
 * board_flash_program with TI's F021 flash API (C2000Ware: libraries/flash_api/f2837xd,
 * F021_API_F2837xD_FPU32.lib, header F021_F2837xD_C28x.h). Built only with cl2000 and
 * -DSERVO_F021_API=ON; the API library and this file run from RAM (.TI.ramfunc).
 * Erase the sector, program n words in 64-bit (4-word) steps with automatic ECC, verify.
 * UNVERIFIED: written against the API's documented calls, never built here (no TI tools) nor
 * run on a device. On the dual-core part CPU1 owns the flash pump after reset.
 */
#if defined(SERVO_F021_API)
#include <stdbool.h>
#include <stdint.h>

#include "F021_F2837xD_C28x.h"
#include "board_f28379d/board.h"
#include "board_f28379d/ti_shim.h"

#define F021_SECTOR_WORDS UINT32_C(0x2000)
#define F021_STEP 4

bool board_flash_program(uint32_t sector_addr, const uint16_t *words, int32_t n);

static bool f021_wait(void)
{
    while (Fapi_checkFsmForReady() != Fapi_Status_FsmReady) {
        board_watchdog_kick();
    }
    return Fapi_getFsmStatus() == 0u;
}

F28_RAMFUNC bool board_flash_program(uint32_t sector_addr, const uint16_t *words, int32_t n)
{
    static bool initialised;
    Fapi_FlashStatusWordType fail;
    bool ok = true;
    F28_EALLOW;
    if (!initialised) {
        ok = Fapi_initializeAPI(F021_CPU0_BASE_ADDRESS, (uint32)(F28_SYSCLK_HZ / INT32_C(1000000))) == Fapi_Status_Success &&
             Fapi_setActiveFlashBank(Fapi_FlashBank0) == Fapi_Status_Success;
        initialised = ok;
    }
    if (ok) {
        ok = Fapi_issueAsyncCommandWithAddress(Fapi_EraseSector, (uint32 *)sector_addr) == Fapi_Status_Success &&
             f021_wait() &&
             Fapi_doBlankCheck((uint32 *)sector_addr, F021_SECTOR_WORDS / UINT32_C(2), &fail) == Fapi_Status_Success;
    }
    for (int32_t i = 0; ok && i < n; i += F021_STEP) {
        uint16_t buf[F021_STEP];
        for (int32_t k = 0; k < F021_STEP; ++k) {
            buf[k] = (i + k < n) ? words[i + k] : 0xFFFFu;
        }
        ok = Fapi_issueProgrammingCommand((uint32 *)(sector_addr + (uint32_t)i), buf, F021_STEP, 0, 0,
                                          Fapi_AutoEccGeneration) == Fapi_Status_Success &&
             f021_wait();
    }
    if (ok) {
        ok = Fapi_doVerify((uint32 *)sector_addr, (uint32)n / 2u, (uint32 *)(uintptr_t)words, &fail) ==
             Fapi_Status_Success;
    }
    F28_EDIS;
    return ok;
}
#else
typedef int board_nvm_f021_unused_t; /* this translation unit is empty without the flash API */
#endif
