/* SPDX-License-Identifier: Apache-2.0 */
/*
 * can.c — bxCAN1 (PB8 RX, PB9 TX, AF9), 500 kbit/s, classic CAN 2.0
 * (RM0090 32). APB1 42 MHz / BRP 6 = 7 MHz, 14 tq per bit: sync 1 + BS1 11
 * + BS2 2 -> sample point 85.7 %, SJW 1. Automatic bus-off recovery (ABOM),
 * transmit in FIFO order (TXFP). send/recv never block.
 *
 * Acceptance (RM0090 32.7.4): stm32_can_init leaves every filter bank
 * inactive, so nothing is received until stm32_can_set_filter programs the
 * command ids, in 16-bit identifier-list mode with RTR = IDE = 0: only
 * standard data frames with exactly those ids pass. The first id (the
 * operator stop) has filter bank 0 and FIFO 0 to itself; the others share
 * FIFO 1, and recv empties FIFO 0 first, so a flood on the other command
 * ids cannot queue ahead of a stop. recv drops any remote (RTR) or extended
 * frame that still arrives (counted in rx_rtr_dropped), releasing its slot.
 */
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

#define CAN_BRP 6u
#define CAN_BS1 11u
#define CAN_BS2 2u
_Static_assert(STM32_APB1_HZ / (CAN_BRP * (1u + CAN_BS1 + CAN_BS2)) == STM32_CAN_BITRATE &&
                   STM32_APB1_HZ % (CAN_BRP * (1u + CAN_BS1 + CAN_BS2)) == 0u,
               "CAN bit rate not exact");
_Static_assert(CAN_BS1 >= 1u && CAN_BS1 <= 16u && CAN_BS2 >= 1u && CAN_BS2 <= 8u, "CAN segments");

static uint32_t s_tx_dropped, s_rx_overflows, s_error_frames, s_last_esr, s_rx_dropped;

hal_status_t stm32_can_init(void)
{
    stm32_can_t *c = STM32_CAN1;
    STM32_RCC->APB1ENR |= STM32_RCC_APB1ENR_CAN1;
    (void)STM32_RCC->APB1ENR;
    stm32_pin_config(STM32_GPIOB, 8u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_UP, 9u);
    stm32_pin_config(STM32_GPIOB, 9u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_NONE, 9u);
    c->MCR = STM32_CAN_MCR_INRQ; /* leaves sleep, enters init */
    if (!stm32_wait_set(&c->MSR, STM32_CAN_MSR_INAK | STM32_CAN_MSR_SLAK, STM32_CAN_MSR_INAK, 2000u))
        return HAL_E_TIMEOUT;
    c->MCR = STM32_CAN_MCR_INRQ | STM32_CAN_MCR_ABOM | STM32_CAN_MCR_TXFP;
    c->BTR = (CAN_BRP - 1u) | ((CAN_BS1 - 1u) << 16) | ((CAN_BS2 - 1u) << 20) | (0u << 24);
    c->FMR |= STM32_CAN_FMR_FINIT;
    c->FA1R &= ~((1u << STM32_CAN_FILTER_BANKS_CAN1) - 1u); /* no bank active: nothing accepted yet */
    c->FMR &= ~STM32_CAN_FMR_FINIT;
    c->MCR &= ~STM32_CAN_MCR_INRQ; /* needs 11 recessive bits on RX */
    if (!stm32_wait_set(&c->MSR, STM32_CAN_MSR_INAK, 0u, 2000u)) return HAL_E_TIMEOUT;
    return HAL_OK;
}

hal_status_t stm32_can_set_filter(const uint16_t *ids, uint32_t n)
{
    if (!ids || n < 1u || n > 1u + 4u * (STM32_CAN_FILTER_BANKS_CAN1 - 1u)) return HAL_E_PARAM;
    for (uint32_t i = 0; i < n; i++) {
        if (ids[i] > 0x7FFu) return HAL_E_PARAM;
    }
    stm32_can_t *c = STM32_CAN1;
    const uint32_t banks = (1u << STM32_CAN_FILTER_BANKS_CAN1) - 1u;
    c->FMR |= STM32_CAN_FMR_FINIT;
    c->FA1R &= ~banks;
    /* bank 0: the first id in all four entries, FIFO 0; banks 1..: four ids
     * each (the last repeated to fill a bank), FIFO 1 */
    const uint32_t used = 1u + (n - 1u + 3u) / 4u;
    uint32_t m = 0u, fifo1 = 0u;
    for (uint32_t b = 0; b < used; b++) {
        uint32_t e[4];
        for (uint32_t k = 0; k < 4u; k++) {
            uint32_t i = b == 0u ? 0u : 1u + 4u * (b - 1u) + k;
            if (i >= n) i = n - 1u;
            e[k] = STM32_CAN_FILTER16_STD(ids[i]);
        }
        c->FB[b].FR1 = e[0] | (e[1] << 16);
        c->FB[b].FR2 = e[2] | (e[3] << 16);
        m |= 1u << b;
        if (b > 0u) fifo1 |= 1u << b;
    }
    if (n == 1u) fifo1 = 0u;
    c->FM1R = (c->FM1R & ~banks) | m; /* identifier list */
    c->FS1R &= ~banks;                /* 16-bit scale */
    c->FFA1R = (c->FFA1R & ~banks) | fifo1;
    c->FA1R |= m;
    c->FMR &= ~STM32_CAN_FMR_FINIT;
    return HAL_OK;
}

static hal_status_t can_send(void *ctx, const hal_can_frame_t *f)
{
    (void)ctx;
    if (!f || f->len > 8u) return HAL_E_PARAM;
    const int ext = (f->id & HAL_CAN_EFF) != 0u;
    const uint32_t id = f->id & ~HAL_CAN_EFF;
    if (ext ? id > 0x1FFFFFFFu : id > 0x7FFu) return HAL_E_PARAM;
    stm32_can_t *c = STM32_CAN1;
    const uint32_t tsr = c->TSR;
    uint32_t mb = 3u;
    for (uint32_t k = 0; k < 3u; k++) {
        if (tsr & (STM32_CAN_TSR_TME0 << k)) {
            mb = k;
            break;
        }
    }
    if (mb == 3u) {
        s_tx_dropped++;
        return HAL_E_AGAIN;
    }
    uint32_t lo = 0u, hi = 0u;
    for (uint32_t k = 0; k < f->len; k++) {
        if (k < 4u)
            lo |= (uint32_t)f->data[k] << (8u * k);
        else
            hi |= (uint32_t)f->data[k] << (8u * (k - 4u));
    }
    c->TX[mb].TDTR = f->len;
    c->TX[mb].TDLR = lo;
    c->TX[mb].TDHR = hi;
    c->TX[mb].TIR = ext ? ((id << 3) | STM32_CAN_TIR_IDE | STM32_CAN_TIR_TXRQ) : ((id << 21) | STM32_CAN_TIR_TXRQ);
    return HAL_OK;
}

/* FIFO k's status register: RF0R or RF1R (same bit layout). */
static STM32_REG *rfr(stm32_can_t *c, uint32_t k)
{
    return k ? &c->RF1R : &c->RF0R;
}

static hal_status_t can_recv(void *ctx, hal_can_frame_t *f)
{
    (void)ctx;
    if (!f) return HAL_E_PARAM;
    stm32_can_t *c = STM32_CAN1;
    /* FIFO 0 (the stop) first; at most 3 + 3 frames to look at */
    for (uint32_t tries = 0, k = 0; tries < 6u && k < 2u; tries++) {
        STM32_REG *r = rfr(c, k);
        const uint32_t rf = *r;
        if (rf & STM32_CAN_RF0R_FOVR0) {
            s_rx_overflows++;
            *r = STM32_CAN_RF0R_FOVR0;
        }
        if ((rf & STM32_CAN_RF0R_FMP0_MASK) == 0u) {
            k++;
            continue;
        }
        const uint32_t rir = c->RX[k].RIR;
        if (rir & (STM32_CAN_RIR_RTR | STM32_CAN_RIR_IDE)) {
            s_rx_dropped++; /* remote or extended: not a command */
            *r = STM32_CAN_RF0R_RFOM0;
            continue;
        }
        f->id = (rir >> 21) & 0x7FFu;
        uint32_t len = c->RX[k].RDTR & 0xFu;
        if (len > 8u) len = 8u;
        f->len = (uint8_t)len;
        const uint32_t lo = c->RX[k].RDLR, hi = c->RX[k].RDHR;
        for (uint32_t b = 0; b < 8u; b++) {
            f->data[b] = (uint8_t)((b < 4u ? lo >> (8u * b) : hi >> (8u * (b - 4u))) & 0xFFu);
        }
        *r = STM32_CAN_RF0R_RFOM0; /* release the FIFO slot */
        return HAL_OK;
    }
    return HAL_E_AGAIN;
}

uint32_t stm32_can_rx_dropped(void)
{
    return s_rx_dropped;
}

static hal_status_t can_status(void *ctx, hal_can_status_t *st)
{
    (void)ctx;
    if (!st) return HAL_E_PARAM;
    stm32_can_t *c = STM32_CAN1;
    const uint32_t esr = c->ESR;
    /* LEC != 0: an error was seen since the last look; set it to 7 (unused
     * code, "set by software") so the next one is counted again. */
    if ((esr & STM32_CAN_ESR_LEC_MASK) != 0u && (esr & STM32_CAN_ESR_LEC_MASK) != STM32_CAN_ESR_LEC_MASK) {
        s_error_frames++;
    }
    c->ESR = STM32_CAN_ESR_LEC_MASK;
    s_last_esr = esr;
    st->bus_off = (uint8_t)((esr & STM32_CAN_ESR_BOFF) != 0u);
    st->error_passive = (uint8_t)((esr & STM32_CAN_ESR_EPVF) != 0u);
    st->tec = (uint8_t)((esr >> 16) & 0xFFu);
    st->rec = (uint8_t)((esr >> 24) & 0xFFu);
    st->rx_overflows = s_rx_overflows;
    st->tx_dropped = s_tx_dropped;
    st->error_frames = s_error_frames;
    return HAL_OK;
}

const hal_can_t stm32_hal_can = {can_send, can_recv, can_status, 0};
