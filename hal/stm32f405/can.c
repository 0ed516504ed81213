/*
 * can.c — bxCAN1 (PB8 RX, PB9 TX, AF9), 500 kbit/s, classic CAN 2.0
 * (RM0090 32). APB1 42 MHz / BRP 6 = 7 MHz, 14 tq per bit: sync 1 + BS1 11
 * + BS2 2 -> sample point 85.7 %, SJW 1. One accept-all 32-bit mask filter
 * into FIFO 0, automatic bus-off recovery (ABOM), transmit in FIFO order
 * (TXFP). send/recv never block.
 */
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

#define CAN_BRP 6u
#define CAN_BS1 11u
#define CAN_BS2 2u
_Static_assert(STM32_APB1_HZ / (CAN_BRP * (1u + CAN_BS1 + CAN_BS2)) == STM32_CAN_BITRATE &&
               STM32_APB1_HZ % (CAN_BRP * (1u + CAN_BS1 + CAN_BS2)) == 0u, "CAN bit rate not exact");
_Static_assert(CAN_BS1 >= 1u && CAN_BS1 <= 16u && CAN_BS2 >= 1u && CAN_BS2 <= 8u, "CAN segments");

static uint32_t s_tx_dropped, s_rx_overflows, s_error_frames, s_last_esr;

hal_status_t stm32_can_init(void)
{
    stm32_can_t *c = STM32_CAN1;
    STM32_RCC->APB1ENR |= STM32_RCC_APB1ENR_CAN1;
    (void)STM32_RCC->APB1ENR;
    stm32_pin_config(STM32_GPIOB, 8u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_UP, 9u);
    stm32_pin_config(STM32_GPIOB, 9u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_NONE, 9u);
    c->MCR = STM32_CAN_MCR_INRQ;                      /* leaves sleep, enters init */
    if (!stm32_wait_set(&c->MSR, STM32_CAN_MSR_INAK | STM32_CAN_MSR_SLAK, STM32_CAN_MSR_INAK, 2000u))
        return HAL_E_TIMEOUT;
    c->MCR = STM32_CAN_MCR_INRQ | STM32_CAN_MCR_ABOM | STM32_CAN_MCR_TXFP;
    c->BTR = (CAN_BRP - 1u) | ((CAN_BS1 - 1u) << 16) | ((CAN_BS2 - 1u) << 20) | (0u << 24);
    c->FMR |= STM32_CAN_FMR_FINIT;
    c->FA1R &= ~1u;
    c->FM1R &= ~1u;            /* mask mode */
    c->FS1R |= 1u;             /* 32-bit */
    c->FFA1R &= ~1u;           /* FIFO 0 */
    c->FB[0].FR1 = 0u;
    c->FB[0].FR2 = 0u;         /* mask 0: accept everything */
    c->FA1R |= 1u;
    c->FMR &= ~STM32_CAN_FMR_FINIT;
    c->MCR &= ~STM32_CAN_MCR_INRQ;                    /* needs 11 recessive bits on RX */
    if (!stm32_wait_set(&c->MSR, STM32_CAN_MSR_INAK, 0u, 2000u)) return HAL_E_TIMEOUT;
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
        if (tsr & (STM32_CAN_TSR_TME0 << k)) { mb = k; break; }
    }
    if (mb == 3u) {
        s_tx_dropped++;
        return HAL_E_AGAIN;
    }
    uint32_t lo = 0u, hi = 0u;
    for (uint32_t k = 0; k < f->len; k++) {
        if (k < 4u) lo |= (uint32_t)f->data[k] << (8u * k);
        else hi |= (uint32_t)f->data[k] << (8u * (k - 4u));
    }
    c->TX[mb].TDTR = f->len;
    c->TX[mb].TDLR = lo;
    c->TX[mb].TDHR = hi;
    c->TX[mb].TIR = ext ? ((id << 3) | STM32_CAN_TIR_IDE | STM32_CAN_TIR_TXRQ)
                        : ((id << 21) | STM32_CAN_TIR_TXRQ);
    return HAL_OK;
}

static hal_status_t can_recv(void *ctx, hal_can_frame_t *f)
{
    (void)ctx;
    if (!f) return HAL_E_PARAM;
    stm32_can_t *c = STM32_CAN1;
    const uint32_t rf = c->RF0R;
    if (rf & STM32_CAN_RF0R_FOVR0) {
        s_rx_overflows++;
        c->RF0R = STM32_CAN_RF0R_FOVR0;
    }
    if ((rf & STM32_CAN_RF0R_FMP0_MASK) == 0u) return HAL_E_AGAIN;
    const uint32_t rir = c->RX[0].RIR;
    f->id = (rir & STM32_CAN_TIR_IDE) ? (((rir >> 3) & 0x1FFFFFFFu) | HAL_CAN_EFF) : ((rir >> 21) & 0x7FFu);
    uint32_t len = c->RX[0].RDTR & 0xFu;
    if (len > 8u) len = 8u;
    f->len = (uint8_t)len;
    const uint32_t lo = c->RX[0].RDLR, hi = c->RX[0].RDHR;
    for (uint32_t k = 0; k < 8u; k++) {
        f->data[k] = (uint8_t)((k < 4u ? lo >> (8u * k) : hi >> (8u * (k - 4u))) & 0xFFu);
    }
    c->RF0R = STM32_CAN_RF0R_RFOM0;                   /* release the FIFO slot */
    return HAL_OK;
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

const hal_can_t stm32_hal_can = { can_send, can_recv, can_status, 0 };
