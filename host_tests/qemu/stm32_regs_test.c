/* SPDX-License-Identifier: Apache-2.0 */
/*
 * stm32_regs_test.c — host unit test of the STM32F405 HAL backend at the
 * register level (the parts QEMU does not model: TIM1 PWM/dead time/break,
 * bxCAN, IWDG, I2C, GPIO, ADC supply monitor).
 *
 * hal/stm32f405/{motor,can,iwdg,i2c,gpio,power}.c are compiled with
 * STM32_REGS_HOST_TEST, which maps every register block into RAM
 * (stm32_test_block). The test provides the time base (a counter that
 * advances per read) and a tiny hardware model in stm32_wait_set for the
 * acknowledge bits the drivers wait for, then checks the values the drivers
 * write against RM0090: timer period, dead-time code, break and idle
 * configuration, duty to compare mapping, motors-off on every fault path,
 * CAN bit timing, mailbox encoding/decoding, error counters, watchdog
 * prescaler/reload, I2C clock registers, NACK and timeout with bounded
 * waits and recovery, GPIO polarity, ADC scaling. The I2C master runs
 * against a bus model (ACK/NACK per byte, exact byte counts) and, at the
 * end, carries the real ICM-20948 driver against the chip model
 * (hal/host/icm20948_model.h).
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../common/tcase.h"
#include "hal_stm32f405.h"
#include "icm20948.h"
#include "icm20948_model.h"
#include "stm32f405_regs.h"

/* RAM register blocks: stm32_test_blocks.c */
void stm32_test_blocks_clear(void);

static void regs_reset(void)
{
    stm32_test_blocks_clear();
}

/* ---- time base and hardware acknowledges ---- */
static uint32_t s_cyc;
static uint32_t s_polls;

uint32_t stm32_cycles(void)
{
    s_cyc += 7u;
    return s_cyc;
}

static icm20948_model_t *s_icm; /* chip model on the bus: delays are its time too */

void stm32_delay_us(uint32_t us)
{
    s_cyc += us * 168u;
    if (s_icm) icm20948_model_delay_us(s_icm, us);
}

static int s_can_leaves_init = 1;

int stm32_wait_set(const volatile uint32_t *reg, uint32_t mask, uint32_t want, uint32_t timeout_us)
{
    /* bxCAN: INAK follows INRQ (when the bus lets it) */
    if (reg == &STM32_CAN1->MSR) {
        if (STM32_CAN1->MCR & STM32_CAN_MCR_INRQ) {
            STM32_CAN1->MSR = STM32_CAN_MSR_INAK;
        } else if (s_can_leaves_init) {
            STM32_CAN1->MSR = 0u;
        }
    }
    if (reg == &STM32_IWDG->SR) STM32_IWDG->SR = 0u; /* PVU/RVU done */
    for (uint32_t k = 0; k < timeout_us * 42u + 16u; k++) {
        s_polls++;
        if ((*reg & mask) == want) return 1;
        s_cyc += 4u;
    }
    return (*reg & mask) == want;
}

static uint32_t af_of(stm32_gpio_t *g, uint32_t pin)
{
    return (g->AFR[pin >> 3] >> ((pin & 7u) * 4u)) & 0xFu;
}

static uint32_t mode_of(stm32_gpio_t *g, uint32_t pin)
{
    return (g->MODER >> (pin * 2u)) & 3u;
}

static void test_motor(void)
{
    regs_reset();
    stm32_tim_t *t = STM32_TIM1;
    CHECK(stm32_motor_init() == HAL_OK);
    CHECK(t->ARR == 4200u); /* 168 MHz / (2 x 20 kHz) */
    CHECK((t->CR1 & (3u << 5)) == STM32_TIM_CR1_CMS_CENTER1 && (t->CR1 & STM32_TIM_CR1_CEN));
    const uint32_t dtg = t->BDTR & 0xFFu;
    CHECK(dtg == 84u); /* DTG[7] = 0: 84 x 5.95 ns */
    CHECK(fabs((double)dtg * 1e9 / 168e6 - 500.0) < 6.0);
    CHECK(t->BDTR & STM32_TIM_BDTR_BKE);
    CHECK(!(t->BDTR & STM32_TIM_BDTR_BKP)); /* break active low */
    CHECK(!(t->BDTR & STM32_TIM_BDTR_AOE)); /* only software re-enables */
    CHECK((t->BDTR & (STM32_TIM_BDTR_OSSI | STM32_TIM_BDTR_OSSR)) == (STM32_TIM_BDTR_OSSI | STM32_TIM_BDTR_OSSR));
    CHECK(!(t->BDTR & STM32_TIM_BDTR_MOE)); /* motors start disabled */
    CHECK(((t->BDTR >> 8) & 3u) == 3u);     /* LOCK level 3: dead time, break, modes locked */
    CHECK((t->CR2 & 0x3F00u) == 0u);        /* OISx = OISxN = 0: idle low */
    CHECK(t->CCER == (STM32_TIM_CCER_CC1E | STM32_TIM_CCER_CC1NE | STM32_TIM_CCER_CC2E | STM32_TIM_CCER_CC2NE));
    CHECK(((t->CCMR1 >> 4) & 7u) == 6u && ((t->CCMR1 >> 12) & 7u) == 6u);
    CHECK(t->CCR1 == 2100u && t->CCR2 == 2100u);
    CHECK(t->DIER & STM32_TIM_DIER_BIE);
    CHECK(STM32_NVIC_ISER[0] & (1u << 24));
    CHECK(af_of(STM32_GPIOA, 8) == 1u && af_of(STM32_GPIOA, 9) == 1u && af_of(STM32_GPIOB, 12) == 1u &&
          af_of(STM32_GPIOB, 13) == 1u && af_of(STM32_GPIOB, 14) == 1u);
    CHECK(mode_of(STM32_GPIOA, 8) == 2u && mode_of(STM32_GPIOB, 14) == 2u);
    CHECK(STM32_GPIOB->BSRR == (1u << 16)); /* gate-driver enable driven low */
    CHECK(STM32_DBGMCU->APB2_FZ & 1u);      /* debugger halt: TIM1 outputs off */

    const hal_motor_t *m = &stm32_hal_motor;
    float d[2] = {0.5f, -1.0f};
    CHECK(m->set(m->ctx, d) == HAL_OK);
    CHECK(t->CCR1 == 2100u && t->CCR2 == 2100u); /* disabled: 50 % = no torque */
    STM32_GPIOB->IDR = 0u;                       /* break input low (asserted) */
    CHECK(m->enable(m->ctx, 1) == HAL_E_BUS);
    CHECK(!(t->BDTR & STM32_TIM_BDTR_MOE));
    STM32_GPIOB->IDR = 1u << 12; /* released */
    CHECK(m->enable(m->ctx, 1) == HAL_OK);
    CHECK(t->BDTR & STM32_TIM_BDTR_MOE);
    CHECK(STM32_GPIOB->BSRR == 1u); /* enable high */
    CHECK(m->set(m->ctx, d) == HAL_OK);
    CHECK(t->CCR1 == 3150u && t->CCR2 == 0u); /* (1 + d) / 2 of 4200 */
    float big[2] = {3.0f, -7.0f};
    CHECK(m->set(m->ctx, big) == HAL_OK);
    CHECK(t->CCR1 == 4200u && t->CCR2 == 0u); /* clamped */
    float nan2[2] = {NAN, 0.0f};
    CHECK(m->set(m->ctx, nan2) == HAL_E_PARAM);
    CHECK(!(t->BDTR & STM32_TIM_BDTR_MOE) && t->CCR1 == 2100u && STM32_GPIOB->BSRR == (1u << 16));
    /* a set after the NaN does not bring the drive back */
    CHECK(m->set(m->ctx, d) == HAL_OK && t->CCR1 == 2100u);
    CHECK(m->enable(m->ctx, 1) == HAL_OK);
    CHECK(t->DIER & STM32_TIM_DIER_BIE);
    TIM1_BRK_TIM9_IRQHandler(); /* hardware break fired */
    CHECK(!(t->BDTR & STM32_TIM_BDTR_MOE) && STM32_GPIOB->BSRR == (1u << 16));
    /* BIF stays set while BKIN is low (RM0090 17.4.5): the interrupt masks
     * itself, else it would re-enter until the watchdog reset */
    CHECK(!(t->DIER & STM32_TIM_DIER_BIE));
    /* the caller that still thinks the motors run is told, every time */
    CHECK(m->set(m->ctx, d) == HAL_E_BUS && t->CCR1 == 2100u && !(t->BDTR & STM32_TIM_BDTR_MOE));
    CHECK(m->set(m->ctx, d) == HAL_E_BUS && t->CCR1 == 2100u);
    CHECK(m->enable(m->ctx, 1) == HAL_OK); /* BKIN high again: software re-enables */
    CHECK((t->DIER & STM32_TIM_DIER_BIE) && (t->BDTR & STM32_TIM_BDTR_MOE));
    CHECK(m->set(m->ctx, d) == HAL_OK && t->CCR1 == 3150u);
    TIM1_BRK_TIM9_IRQHandler();
    CHECK(m->enable(m->ctx, 0) == HAL_OK); /* acknowledged by disabling */
    CHECK(m->set(m->ctx, d) == HAL_OK && t->CCR1 == 2100u);
    t->DIER |= STM32_TIM_DIER_BIE;
    TIM1_BRK_TIM9_IRQHandler(); /* a break while disabled is no error */
    CHECK(m->set(m->ctx, d) == HAL_OK && t->CCR1 == 2100u);
    CHECK(m->enable(m->ctx, 1) == HAL_OK);
    stm32_motor_kill(); /* what every fault handler calls */
    CHECK(!(t->BDTR & STM32_TIM_BDTR_MOE) && STM32_GPIOB->BSRR == (1u << 16));
    CHECK(m->enable(m->ctx, 1) == HAL_OK);
    CHECK(m->enable(m->ctx, 0) == HAL_OK);
    CHECK(!(t->BDTR & STM32_TIM_BDTR_MOE) && t->CCR1 == 2100u && t->CCR2 == 2100u);
    CHECK(m->set(m->ctx, 0) == HAL_E_PARAM);
}

static void test_can(void)
{
    regs_reset();
    stm32_can_t *c = STM32_CAN1;
    s_can_leaves_init = 1;
    CHECK(stm32_can_init() == HAL_OK);
    const uint32_t btr = c->BTR;
    const uint32_t brp = (btr & 0x3FFu) + 1u, ts1 = ((btr >> 16) & 0xFu) + 1u, ts2 = ((btr >> 20) & 7u) + 1u;
    CHECK(STM32_APB1_HZ % (brp * (1u + ts1 + ts2)) == 0u);
    CHECK(STM32_APB1_HZ / (brp * (1u + ts1 + ts2)) == 500000u);
    const double sp = (1.0 + ts1) / (1.0 + ts1 + ts2);
    CHECK(sp > 0.80 && sp < 0.90);   /* CiA: 87.5 % nominal */
    CHECK((btr & (3u << 30)) == 0u); /* not loop-back / silent */
    CHECK(c->MCR & STM32_CAN_MCR_ABOM);
    CHECK(!(c->MCR & STM32_CAN_MCR_INRQ));
    /* issue 11: the filter accepted every id. After init no bank is active
     * (nothing is received) until the command ids are programmed. */
    CHECK((c->FA1R & 0x3FFFu) == 0u);
    CHECK(!(c->FMR & STM32_CAN_FMR_FINIT));
    static const uint16_t ids[4] = {0x100u, 0x101u, 0x102u, 0x103u};
    CHECK(stm32_can_set_filter(ids, 4u) == HAL_OK);
    CHECK(!(c->FMR & STM32_CAN_FMR_FINIT));
    CHECK((c->FA1R & 0x3FFFu) == 3u);                    /* banks 0 and 1 only */
    CHECK((c->FM1R & 3u) == 3u && (c->FS1R & 3u) == 0u); /* identifier list, 16-bit */
    CHECK((c->FFA1R & 3u) == 2u);                        /* the stop: FIFO 0; the others: FIFO 1 */
    /* 16-bit entries STID[10:0] RTR IDE EXID[17:15] (RM0090 Fig. 342): RTR = IDE = 0 */
    CHECK(c->FB[0].FR1 == ((0x100u << 5) | (0x100u << 21)) && c->FB[0].FR2 == c->FB[0].FR1);
    CHECK(c->FB[1].FR1 == ((0x101u << 5) | (0x102u << 21)) && c->FB[1].FR2 == ((0x103u << 5) | (0x103u << 21)));
    /* an acceptance model of the programmed banks (list mode, 16-bit): only
     * the four standard data frames pass, no remote frame, no extended id */
    int passed = 0, rtr_passed = 0;
    for (uint32_t id = 0; id <= 0x7FFu; id++) {
        for (uint32_t rtr = 0; rtr < 2u; rtr++) {
            const uint32_t entry = (id << 5) | (rtr << 4);
            int hit = 0;
            for (uint32_t b = 0; b < 14u; b++) {
                if (!(c->FA1R & (1u << b))) continue;
                const uint32_t r[2] = {c->FB[b].FR1, c->FB[b].FR2};
                for (uint32_t k = 0; k < 4u; k++) hit |= ((r[k / 2u] >> (16u * (k % 2u))) & 0xFFFFu) == entry;
            }
            passed += hit && !rtr;
            rtr_passed += hit && rtr;
            if (hit && !rtr) CHECK(id >= 0x100u && id <= 0x103u);
        }
    }
    CHECK(passed == 4 && rtr_passed == 0);
    /* a longer list: the last id repeated to fill its bank; bad lists refused */
    static const uint16_t six[6] = {0x120u, 0x121u, 0x122u, 0x123u, 0x124u, 0x125u};
    CHECK(stm32_can_set_filter(six, 6u) == HAL_OK);
    CHECK((c->FA1R & 0x3FFFu) == 7u && (c->FFA1R & 7u) == 6u);
    CHECK(c->FB[2].FR1 == ((0x125u << 5) | (0x125u << 21)));
    CHECK(stm32_can_set_filter(ids, 1u) == HAL_OK && (c->FA1R & 0x3FFFu) == 1u && (c->FFA1R & 1u) == 0u);
    const uint16_t too_big[2] = {0x100u, 0x800u};
    uint32_t fa = c->FA1R;
    CHECK(stm32_can_set_filter(too_big, 2u) == HAL_E_PARAM && c->FA1R == fa);
    CHECK(stm32_can_set_filter(ids, 0u) == HAL_E_PARAM && stm32_can_set_filter(NULL, 1u) == HAL_E_PARAM);
    CHECK(stm32_can_set_filter(ids, 54u) == HAL_E_PARAM);
    CHECK(af_of(STM32_GPIOB, 8) == 9u && af_of(STM32_GPIOB, 9) == 9u);

    const hal_can_t *h = &stm32_hal_can;
    hal_can_frame_t f = {0x123u, 3u, {1, 2, 3, 0, 0, 0, 0, 0}};
    c->TSR = STM32_CAN_TSR_TME0 << 1; /* only mailbox 1 free */
    CHECK(h->send(h->ctx, &f) == HAL_OK);
    CHECK(c->TX[1].TIR == ((0x123u << 21) | STM32_CAN_TIR_TXRQ) && c->TX[1].TDTR == 3u && c->TX[1].TDLR == 0x030201u &&
          c->TX[1].TDHR == 0u);
    hal_can_frame_t e = {0x1ABCDEu | HAL_CAN_EFF, 8u, {1, 2, 3, 4, 5, 6, 7, 8}};
    c->TSR = STM32_CAN_TSR_TME0;
    CHECK(h->send(h->ctx, &e) == HAL_OK);
    CHECK(c->TX[0].TIR == ((0x1ABCDEu << 3) | STM32_CAN_TIR_IDE | STM32_CAN_TIR_TXRQ) && c->TX[0].TDLR == 0x04030201u &&
          c->TX[0].TDHR == 0x08070605u);
    c->TSR = 0u; /* all three busy */
    CHECK(h->send(h->ctx, &f) == HAL_E_AGAIN);
    hal_can_frame_t bad = {0x800u, 1u, {0}};
    c->TSR = STM32_CAN_TSR_TME0;
    CHECK(h->send(h->ctx, &bad) == HAL_E_PARAM);
    bad.id = 0x10u;
    bad.len = 9u;
    CHECK(h->send(h->ctx, &bad) == HAL_E_PARAM);

    hal_can_frame_t r;
    c->RF0R = 0u;
    CHECK(h->recv(h->ctx, &r) == HAL_E_AGAIN);
    c->RF0R = 1u | STM32_CAN_RF0R_FOVR0;
    c->RX[0].RIR = 0x456u << 21;
    c->RX[0].RDTR = 2u;
    c->RX[0].RDLR = 0xBBAAu;
    c->RX[0].RDHR = 0u;
    CHECK(h->recv(h->ctx, &r) == HAL_OK);
    CHECK(r.id == 0x456u && r.len == 2u && r.data[0] == 0xAAu && r.data[1] == 0xBBu);
    CHECK(c->RF0R & STM32_CAN_RF0R_RFOM0); /* slot released */
    c->RF0R = 1u;
    c->RX[0].RIR = (0x1234567u << 3) | STM32_CAN_TIR_IDE;
    c->RX[0].RDTR = 15u;                       /* DLC > 8 is reported as 8 */
    CHECK(h->recv(h->ctx, &r) == HAL_E_AGAIN); /* extended: dropped, not a command */
    CHECK(c->RF0R & STM32_CAN_RF0R_RFOM0);
    /* issue 11: remote (RTR) frames were passed on as commands */
    const uint32_t dropped = stm32_can_rx_dropped();
    c->RF0R = 1u;
    c->RX[0].RIR = (0x101u << 21) | STM32_CAN_RIR_RTR;
    c->RX[0].RDTR = 3u;
    c->RX[0].RDLR = 0x1A0101u; /* even a valid-looking payload */
    CHECK(h->recv(h->ctx, &r) == HAL_E_AGAIN && stm32_can_rx_dropped() == dropped + 1u);
    CHECK(c->RF0R & STM32_CAN_RF0R_RFOM0); /* its slot released */
    /* FIFO 1 (the other commands) is read after FIFO 0 */
    c->RF0R = 0u;
    c->RF1R = 1u;
    c->RX[1].RIR = 0x102u << 21;
    c->RX[1].RDTR = 6u;
    c->RX[1].RDLR = 0x04030201u;
    c->RX[1].RDHR = 0x0605u;
    CHECK(h->recv(h->ctx, &r) == HAL_OK && r.id == 0x102u && r.len == 6u && r.data[5] == 6u);
    CHECK(c->RF1R & STM32_CAN_RF1R_RFOM1);

    c->ESR = STM32_CAN_ESR_BOFF | STM32_CAN_ESR_EPVF | (200u << 16) | (5u << 24) | (3u << 4);
    hal_can_status_t st;
    CHECK(h->status(h->ctx, &st) == HAL_OK);
    CHECK(st.bus_off == 1u && st.error_passive == 1u && st.tec == 200u && st.rec == 5u);
    CHECK(st.tx_dropped == 1u && st.rx_overflows == 1u && st.error_frames == 1u);
    CHECK((c->ESR & STM32_CAN_ESR_LEC_MASK) == STM32_CAN_ESR_LEC_MASK);

    regs_reset();
    s_can_leaves_init = 0; /* RX stuck dominant: never leaves init */
    CHECK(stm32_can_init() == HAL_E_TIMEOUT);
    s_can_leaves_init = 1;
}

static void test_iwdg(void)
{
    regs_reset();
    const hal_watchdog_t *w = &stm32_hal_watchdog;
    STM32_RCC->CSR = STM32_RCC_CSR_IWDGRSTF;
    CHECK(w->caused_reset(w->ctx) == 1);
    CHECK(STM32_RCC->CSR & STM32_RCC_CSR_RMVF);
    static const struct {
        uint32_t ms, pr, rl;
    } k[] = {{50u, 0u, 399u}, {1000u, 1u, 3999u}, {32000u, 6u, 3999u}, {1u, 0u, 7u}};
    for (size_t i = 0; i < sizeof k / sizeof k[0]; i++) {
        CHECK(w->start(w->ctx, k[i].ms) == HAL_OK);
        CHECK(STM32_IWDG->PR == k[i].pr && STM32_IWDG->RLR == k[i].rl);
        const double t_ms = (double)(STM32_IWDG->RLR + 1u) * (double)(4u << STM32_IWDG->PR) / 32.0;
        CHECK(fabs(t_ms - (double)k[i].ms) <= 0.01 * (double)k[i].ms + 0.2);
        CHECK(STM32_IWDG->KR == STM32_IWDG_KEY_RELOAD);
    }
    CHECK(w->start(w->ctx, 0u) == HAL_E_RANGE);
    CHECK(w->start(w->ctx, 40000u) == HAL_E_RANGE);
    CHECK(STM32_DBGMCU->APB1_FZ & STM32_DBGMCU_APB1_FZ_IWDG);
    STM32_IWDG->KR = 0u;
    w->kick(w->ctx);
    CHECK(STM32_IWDG->KR == STM32_IWDG_KEY_RELOAD);
}

/* ---- I2C1 bus model: master peripheral + an ICM-like slave at 0x68 ----
 * Reacts to register reads/writes the way RM0090 27.6 describes them: START
 * -> SB, address in DR -> ADDR (or AF), SR1 then SR2 read clears ADDR,
 * transmitted bytes -> TXE/BTF, received bytes in DR (RXNE) and the shift
 * register (BTF), STOP ends the slave's transmission. The slave has an
 * auto-incrementing register pointer (first written byte). */
enum {
    M_IDLE,
    M_START,
    M_TXADDR,
    M_TX,
    M_RXADDR,
    M_RX
};
static struct {
    uint32_t r[10];
    int mode, fail; /* fail: 0 none, 1 no START ever, 2 NACK, 3 arbitration lost */
    int first_tx, dr_full, sh_full, rx_more;
    uint8_t regs[256], ptr, dr, sh;
    int starts, stops;
    int fetched, nacks, nack_at; /* bytes the slave sent in this read, NACKs the master gave, where */
    icm20948_model_t *icm;       /* slave: this chip model, or regs[] when NULL */
} M;
#define I2C_R(reg) M.r[offsetof(stm32_i2c_t, reg) / 4u]

static uint8_t slave_fetch(void)
{
    uint8_t b = 0;
    if (M.icm) {
        (void)icm20948_model_read(M.icm, M.ptr, &b, 1u, 1000u);
    } else {
        b = M.regs[M.ptr];
    }
    M.ptr++;
    return b;
}

static void slave_store(uint8_t v)
{
    if (M.icm) {
        (void)icm20948_model_write(M.icm, M.ptr, &v, 1u, 1000u);
    } else {
        M.regs[M.ptr] = v;
    }
    M.ptr++;
}

/* The slave sends the next byte only after the master ACKed the previous
 * one. A byte's (N)ACK is the CR1.ACK bit when it is received, except with
 * POS = 1, where ACK applies to the byte after the one in the shift
 * register: the first byte is then ACKed (RM0090 27.3.3, 2-byte read). */
static void m_rx_flags(void)
{
    while (M.rx_more && !(M.dr_full && M.sh_full)) {
        const uint8_t b = slave_fetch();
        const int ack =
            (M.fetched == 0 && (I2C_R(CR1) & STM32_I2C_CR1_POS)) ? 1 : (I2C_R(CR1) & STM32_I2C_CR1_ACK) != 0u;
        M.fetched++;
        if (!ack) {
            M.rx_more = 0;
            M.nacks++;
            M.nack_at = M.fetched - 1;
        }
        if (!M.dr_full) {
            M.dr = b;
            M.dr_full = 1;
        } else {
            M.sh = b;
            M.sh_full = 1;
        }
    }
    I2C_R(SR1) &= ~(STM32_I2C_SR1_RXNE | STM32_I2C_SR1_BTF);
    if (M.dr_full) I2C_R(SR1) |= STM32_I2C_SR1_RXNE;
    if (M.dr_full && M.sh_full) I2C_R(SR1) |= STM32_I2C_SR1_BTF;
}

uint32_t stm32_test_i2c_rd(size_t off)
{
    s_cyc += 3u;
    if (off == offsetof(stm32_i2c_t, SR2) && (I2C_R(SR1) & STM32_I2C_SR1_ADDR)) {
        I2C_R(SR1) &= ~STM32_I2C_SR1_ADDR;
        if (M.mode == M_TXADDR) {
            M.mode = M_TX;
            I2C_R(SR1) |= STM32_I2C_SR1_TXE;
        } else if (M.mode == M_RXADDR) {
            M.mode = M_RX;
            M.dr_full = M.sh_full = 0;
            M.rx_more = 1;
            M.fetched = M.nacks = 0;
            M.nack_at = -1;
            m_rx_flags();
        }
    }
    if (off == offsetof(stm32_i2c_t, DR) && M.mode == M_RX) {
        const uint8_t v = M.dr;
        if (M.sh_full) {
            M.dr = M.sh;
            M.sh_full = 0;
        } else {
            M.dr_full = 0;
        }
        m_rx_flags();
        return v;
    }
    return M.r[off / 4u];
}

void stm32_test_i2c_wr(size_t off, uint32_t v)
{
    if (off == offsetof(stm32_i2c_t, SR1)) { /* rc_w0 */
        I2C_R(SR1) &= v;
        return;
    }
    M.r[off / 4u] = v;
    if (off == offsetof(stm32_i2c_t, CR1)) {
        if (v & STM32_I2C_CR1_START) {
            if (M.fail == 1) return; /* START never generated */
            I2C_R(CR1) &= ~STM32_I2C_CR1_START;
            M.starts++;
            M.mode = M_START;
            I2C_R(SR1) = M.fail == 3 ? STM32_I2C_SR1_ARLO : STM32_I2C_SR1_SB;
        }
        if (v & STM32_I2C_CR1_STOP) {
            I2C_R(CR1) &= ~STM32_I2C_CR1_STOP;
            M.stops++;
            if (M.mode != M_RX) M.mode = M_IDLE;
        }
    } else if (off == offsetof(stm32_i2c_t, DR)) {
        if (M.mode == M_START) {
            I2C_R(SR1) &= ~STM32_I2C_SR1_SB;
            if ((v >> 1) != 0x68u || M.fail == 2) {
                I2C_R(SR1) |= STM32_I2C_SR1_AF;
                M.mode = M_IDLE;
            } else {
                I2C_R(SR1) |= STM32_I2C_SR1_ADDR;
                M.mode = (v & 1u) ? M_RXADDR : M_TXADDR;
                M.first_tx = 1;
            }
        } else if (M.mode == M_TX) {
            if (M.first_tx) {
                M.ptr = (uint8_t)v;
                M.first_tx = 0;
            } else {
                slave_store((uint8_t)v);
            }
            I2C_R(SR1) |= STM32_I2C_SR1_TXE | STM32_I2C_SR1_BTF;
        }
    }
}

static void test_i2c(void)
{
    regs_reset();
    memset(&M, 0, sizeof M);
    STM32_GPIOB->IDR = 1u << 7; /* SDA released */
    CHECK(stm32_i2c_init() == HAL_OK);
    CHECK(I2C_R(CR2) == 42u);
    CHECK(I2C_R(CCR) == (STM32_I2C_CCR_FS | 35u)); /* 42 MHz / (3 x 35) = 400 kHz */
    CHECK(42000000u / (3u * (I2C_R(CCR) & 0xFFFu)) <= 400000u);
    CHECK(I2C_R(TRISE) == 13u); /* 300 ns x 42 MHz + 1 */
    CHECK(I2C_R(CR1) & STM32_I2C_CR1_PE);
    CHECK(af_of(STM32_GPIOB, 6) == 4u && af_of(STM32_GPIOB, 7) == 4u);
    CHECK((STM32_GPIOB->OTYPER & ((1u << 6) | (1u << 7))) == ((1u << 6) | (1u << 7)));

    const hal_bus_t *b = &stm32_hal_i2c_bus;
    uint8_t buf[32];
    CHECK(b->read(b->ctx, 0u, buf, 0u, 1000u) == HAL_E_PARAM);
    CHECK(b->read(b->ctx, 0u, buf, 4u, 0u) == HAL_E_PARAM);
    CHECK(b->write(b->ctx, 0u, 0, 2u, 1000u) == HAL_E_PARAM);

    /* register write: START, address+W, register, data, STOP */
    const uint8_t w[3] = {0x11, 0x22, 0x33};
    M.starts = M.stops = 0;
    CHECK(b->write(b->ctx, 0x10u, w, 3u, 1000u) == HAL_OK);
    CHECK(M.regs[0x10] == 0x11 && M.regs[0x11] == 0x22 && M.regs[0x12] == 0x33);
    CHECK(M.starts == 1 && M.stops == 1);
    /* register reads of every length path (1, 2, 3, >3): START, address+W,
     * register, repeated START, address+R, bytes, one STOP */
    for (int i = 0; i < 256; i++) M.regs[i] = (uint8_t)(i * 7 + 3);
    static const size_t lens[] = {1, 2, 3, 4, 6, 23};
    for (size_t j = 0; j < sizeof lens / sizeof lens[0]; j++) {
        memset(buf, 0, sizeof buf);
        M.starts = M.stops = 0;
        CHECK(b->read(b->ctx, 0x2Du, buf, lens[j], 1000u) == HAL_OK);
        int same = 1;
        for (size_t k = 0; k < lens[j]; k++) same &= buf[k] == (uint8_t)((0x2D + k) * 7 + 3);
        CHECK(same);
        CHECK(M.starts == 2 && M.stops == 1);
        CHECK((I2C_R(CR1) & (STM32_I2C_CR1_ACK | STM32_I2C_CR1_POS)) == 0u);
        /* exactly len bytes left the slave (no over-read of clear-on-read
         * registers), every one ACKed but the last, which is NACKed */
        CHECK(M.fetched == (int)lens[j] && M.nacks == 1 && M.nack_at == (int)lens[j] - 1);
    }
    /* the device does not acknowledge its address */
    M.fail = 2;
    M.stops = 0;
    CHECK(b->read(b->ctx, 0x00u, buf, 1u, 1000u) == HAL_E_NACK);
    CHECK(M.stops == 1); /* the bus is released */
    CHECK(b->write(b->ctx, 0x06u, buf, 1u, 1000u) == HAL_E_NACK);
    /* arbitration lost */
    M.fail = 3;
    CHECK(b->write(b->ctx, 0x06u, buf, 1u, 1000u) == HAL_E_BUS);
    CHECK(I2C_R(CR1) & STM32_I2C_CR1_PE); /* recovered and re-initialised */
    /* nothing ever answers (START never completes): bounded, then recovery */
    M.fail = 1;
    I2C_R(SR1) = 0u;
    const uint32_t t0 = s_cyc;
    CHECK(b->read(b->ctx, 0x2Du, buf, 4u, 1000u) == HAL_E_TIMEOUT);
    CHECK(s_cyc - t0 < 400000u); /* ~1000 us at 168 MHz plus recovery */
    CHECK(I2C_R(CCR) == (STM32_I2C_CCR_FS | 35u) && (I2C_R(CR1) & STM32_I2C_CR1_PE));
    CHECK(af_of(STM32_GPIOB, 6) == 4u && mode_of(STM32_GPIOB, 6) == 2u); /* pins back on I2C */
    /* and the bus works again afterwards */
    M.fail = 0;
    CHECK(b->read(b->ctx, 0x2Du, buf, 2u, 1000u) == HAL_OK && buf[0] == (uint8_t)(0x2D * 7 + 3));
    /* a bus that stays busy: timeout */
    I2C_R(SR2) = STM32_I2C_SR2_BUSY;
    CHECK(b->read(b->ctx, 0x00u, buf, 1u, 500u) == HAL_E_TIMEOUT);
    I2C_R(SR2) = 0u;
    /* SDA held low by a slave even after 9 clocks: recovery reports it */
    STM32_GPIOB->IDR = 0u;
    CHECK(stm32_i2c_recover() == HAL_E_BUS);
    STM32_GPIOB->IDR = 1u << 7;
    CHECK(stm32_i2c_recover() == HAL_OK);

    /* the real ICM-20948 driver over this I2C master, against the chip model */
    static icm20948_model_t im;
    icm20948_model_init(&im);
    M.icm = &im;
    s_icm = &im;
    static icm20948_t dev;
    icm20948_config_t cfg;
    icm20948_config_default(&cfg);
    CHECK(icm20948_init(&dev, b, &cfg, 0) == HAL_OK);
    CHECK(icm20948_mag_present(&dev) == 1);
    const float gyr[3] = {0.25f, -0.5f, 1.0f}, acc[3] = {0.5f, -1.0f, 9.81f}, mag[3] = {20.0f, -5.0f, -40.0f};
    icm20948_model_set_mag(&im, mag);
    icm20948_model_set_imu(&im, gyr, acc, 25.0f);
    icm20948_sample_t smp;
    CHECK(icm20948_read(&dev, &smp) == HAL_OK);
    int close = 1;
    for (int k = 0; k < 3; k++) {
        close &= fabsf(smp.gyr[k] - gyr[k]) < 2e-3f && fabsf(smp.acc[k] - acc[k]) < 1e-2f;
        close &= fabsf(smp.mag[k] - mag[k]) < 0.2f;
    }
    CHECK(close);
    CHECK(smp.flags & HAL_IMU_MAG_VALID);
    im.fault = ICM20948_MODEL_F_WRONG_ID;
    CHECK(icm20948_init(&dev, b, &cfg, 0) == HAL_E_NODEV);
    M.icm = 0;
    s_icm = 0;
}

static void test_gpio(void)
{
    regs_reset();
    CHECK(stm32_gpio_init() == HAL_OK);
    CHECK(mode_of(STM32_GPIOB, 0) == 1u && mode_of(STM32_GPIOB, 1) == 1u);
    CHECK(mode_of(STM32_GPIOC, 0) == 0u && ((STM32_GPIOC->PUPDR >> 0) & 3u) == 1u);
    const hal_gpio_t *g = &stm32_hal_gpio;
    CHECK(g->write(g->ctx, HAL_GPIO_MOTOR_ENABLE, 1) == HAL_OK && STM32_GPIOB->BSRR == 1u);
    CHECK(g->write(g->ctx, HAL_GPIO_LED, 0) == HAL_OK && STM32_GPIOB->BSRR == (1u << 17));
    CHECK(g->write(g->ctx, HAL_GPIO_MOTOR_FAULT, 1) == HAL_E_PARAM);
    int v = -1;
    STM32_GPIOC->IDR = 0u; /* both lines pulled low: asserted */
    CHECK(g->read(g->ctx, HAL_GPIO_MOTOR_FAULT, &v) == HAL_OK && v == 1);
    CHECK(g->read(g->ctx, HAL_GPIO_STOP_BUTTON, &v) == HAL_OK && v == 1);
    STM32_GPIOC->IDR = 3u; /* idle high (pull-ups) */
    CHECK(g->read(g->ctx, HAL_GPIO_MOTOR_FAULT, &v) == HAL_OK && v == 0);
    CHECK(g->read(g->ctx, HAL_GPIO_STOP_BUTTON, &v) == HAL_OK && v == 0);
    CHECK(g->read(g->ctx, HAL_GPIO_NUM_LINES, &v) == HAL_E_PARAM);
    CHECK(g->read(g->ctx, HAL_GPIO_LED, 0) == HAL_E_PARAM);
}

static void test_power(void)
{
    regs_reset();
    CHECK(stm32_power_init() == HAL_OK);
    CHECK(mode_of(STM32_GPIOA, 0) == 3u);
    CHECK((STM32_ADC1->SMPR2 & 7u) == 7u && (STM32_ADC_CCR & (3u << 16)) == STM32_ADC_CCR_ADCPRE_DIV4);
    const hal_power_t *p = &stm32_hal_power;
    float v = -1.0f;
    STM32_ADC1->SR = 0u; /* conversion never ends */
    CHECK(p->supply_v(p->ctx, &v) == HAL_E_TIMEOUT);
    STM32_ADC1->SR = STM32_ADC_SR_EOC;
    STM32_ADC1->DR = 2048u;
    CHECK(p->supply_v(p->ctx, &v) == HAL_OK);
    CHECK(fabsf(v - 2048.0f * 3.3f * 21.0f / 4095.0f) < 1e-3f);
    CHECK(STM32_ADC1->CR2 & STM32_ADC_CR2_SWSTART); /* next conversion started */
    STM32_ADC1->SR = 0u;                            /* not finished yet: last value, no wait */
    STM32_ADC1->DR = 0u;
    const uint32_t polls = s_polls;
    CHECK(p->supply_v(p->ctx, &v) == HAL_OK && v > 34.0f && s_polls == polls);
    CHECK(p->supply_v(p->ctx, 0) == HAL_E_PARAM);
}

int main(void)
{
    test_motor();
    test_can();
    test_iwdg();
    test_i2c();
    test_gpio();
    test_power();
    if (g_fail) {
        printf("stm32_regs_test: %d check(s) failed\n", g_fail);
        return 1;
    }
    printf("stm32_regs_test: all register checks passed\n");
    return 0;
}
