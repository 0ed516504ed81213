/* SPDX-License-Identifier: Apache-2.0 */
/*
 * i2c.c — I2C1 master (PB6 SCL, PB7 SDA, AF4), 400 kHz fast mode, polled,
 * register read/write for hal_bus_t (RM0090 27.3.3 master sequences).
 * Every wait checks one deadline (timeout_us per transfer); after a timeout
 * or bus error the bus is recovered (9 SCL pulses, STOP, peripheral reset).
 */
#include "hal_stm32f405.h"
#include "stm32f405_regs.h"

#define I2C_IMU_ADDR 0x68u /* ICM-20948 with AD0 low (board.md) */
#define SR1_ERR      (STM32_I2C_SR1_BERR | STM32_I2C_SR1_ARLO | STM32_I2C_SR1_AF | STM32_I2C_SR1_OVR)

#if UPRIGHT_EMU
#define CYC_PER_US 1000u
#else
#define CYC_PER_US (STM32_SYSCLK_HZ / 1000000u)
#endif

typedef struct {
    uint32_t t0, budget;
} deadline_t;

/* Register access. The host unit test (STM32_REGS_HOST_TEST) routes the
 * I2C1 registers through a bus model that reacts to reads and writes. */
#ifdef STM32_REGS_HOST_TEST
#define RD(r)    stm32_test_i2c_rd(offsetof(stm32_i2c_t, r))
#define WR(r, v) stm32_test_i2c_wr(offsetof(stm32_i2c_t, r), (v))
#else
#define RD(r)    (STM32_I2C1->r)
#define WR(r, v) (STM32_I2C1->r = (v))
#endif
#define SET(r, m) WR(r, RD(r) | (m))
#define CLR(r, m) WR(r, RD(r) & ~(m))

/* fast mode, DUTY = 0: Thigh = CCR Tpclk, Tlow = 2 CCR Tpclk */
_Static_assert(STM32_APB1_HZ / (3u * STM32_I2C_HZ) >= 1u &&
                   STM32_APB1_HZ / (3u * (STM32_APB1_HZ / (3u * STM32_I2C_HZ))) <= STM32_I2C_HZ,
               "I2C clock must not exceed 400 kHz");

/* 1 when (reg & mask) == 0 within timeout_us: deadline plus poll cap */
#define WAIT_CLEAR(r, mask, timeout_us, ok) \
    do { \
        const uint32_t t0_ = stm32_cycles(), n_ = (timeout_us)*CYC_PER_US; \
        (ok) = 0; \
        for (uint32_t k_ = n_ / 4u + 16u; k_ > 0u; k_--) { \
            if ((RD(r) & (mask)) == 0u) { \
                (ok) = 1; \
                break; \
            } \
            if ((uint32_t)(stm32_cycles() - t0_) >= n_) break; \
        } \
        if (!(ok)) (ok) = (RD(r) & (mask)) == 0u; \
    } while (0)

static void i2c_regs_init(void)
{
    WR(CR1, STM32_I2C_CR1_SWRST);
    WR(CR1, 0u);
    WR(CR2, STM32_APB1_HZ / 1000000u);                                 /* FREQ = 42 */
    WR(CCR, STM32_I2C_CCR_FS | (STM32_APB1_HZ / (3u * STM32_I2C_HZ))); /* Tlow/Thigh = 2 */
    WR(TRISE, (STM32_APB1_HZ / 1000000u) * 300u / 1000u + 1u);         /* 300 ns max rise */
    WR(CR1, STM32_I2C_CR1_PE);
}

static void pins_af(void)
{
    STM32_GPIOB->OTYPER |= (1u << 6) | (1u << 7); /* open drain */
    stm32_pin_config(STM32_GPIOB, 6u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_UP, 4u);
    stm32_pin_config(STM32_GPIOB, 7u, STM32_GPIO_MODE_AF, STM32_GPIO_PULL_UP, 4u);
}

hal_status_t stm32_i2c_recover(void)
{
    stm32_gpio_t *b = STM32_GPIOB;
    WR(CR1, 0u);
    b->BSRR = (1u << 6) | (1u << 7); /* released (open drain) */
    b->OTYPER |= (1u << 6) | (1u << 7);
    stm32_pin_config(b, 6u, STM32_GPIO_MODE_OUT, STM32_GPIO_PULL_UP, 0u);
    stm32_pin_config(b, 7u, STM32_GPIO_MODE_OUT, STM32_GPIO_PULL_UP, 0u);
    for (int k = 0; k < 9; k++) { /* clock out a stuck slave */
        b->BSRR = 1u << (6u + 16u);
        stm32_delay_us(5u);
        b->BSRR = 1u << 6;
        stm32_delay_us(5u);
        if (b->IDR & (1u << 7)) break; /* SDA released */
    }
    b->BSRR = 1u << (7u + 16u); /* STOP: SDA low -> high, SCL high */
    stm32_delay_us(5u);
    b->BSRR = 1u << 7;
    stm32_delay_us(5u);
    const int sda_high = (b->IDR & (1u << 7)) != 0u;
    STM32_RCC->APB1RSTR |= STM32_RCC_APB1RSTR_I2C1;
    STM32_RCC->APB1RSTR &= ~STM32_RCC_APB1RSTR_I2C1;
    pins_af();
    i2c_regs_init();
#if UPRIGHT_EMU
    (void)sda_high;
    return HAL_OK;
#else
    return sda_high ? HAL_OK : HAL_E_BUS;
#endif
}

hal_status_t stm32_i2c_init(void)
{
    STM32_RCC->APB1ENR |= STM32_RCC_APB1ENR_I2C1;
    (void)STM32_RCC->APB1ENR;
    return stm32_i2c_recover(); /* start from a known-idle bus */
}

/* Wait for SR1 & flag. HAL_OK, HAL_E_NACK, HAL_E_BUS or HAL_E_TIMEOUT. */
static hal_status_t wait_sr1(uint32_t flag, const deadline_t *d)
{
    for (uint32_t k = d->budget / 4u + 16u; k > 0u; k--) { /* poll cap: >= 4 cycles each */
        const uint32_t sr1 = RD(SR1);
        if (sr1 & SR1_ERR) {
            WR(SR1, ~SR1_ERR);
            return (sr1 & STM32_I2C_SR1_AF) ? HAL_E_NACK : HAL_E_BUS;
        }
        if (sr1 & flag) return HAL_OK;
        if ((uint32_t)(stm32_cycles() - d->t0) >= d->budget) return HAL_E_TIMEOUT;
    }
    return HAL_E_TIMEOUT;
}

static hal_status_t finish(hal_status_t st)
{
    /* let the STOP complete first: a read-modify-write of CR1 while STOP is
     * still set could request a second STOP after the first one ended */
    if (st == HAL_OK) {
        int ok;
        WAIT_CLEAR(CR1, STM32_I2C_CR1_STOP, 100u, ok);
        if (!ok) st = HAL_E_TIMEOUT;
    }
    CLR(CR1, (STM32_I2C_CR1_POS | STM32_I2C_CR1_ACK));
    if (st == HAL_OK) return st;
    SET(CR1, STM32_I2C_CR1_STOP);
    if (st != HAL_E_NACK) (void)stm32_i2c_recover();
    return st;
}

static hal_status_t start_addr(uint8_t addr_rw, const deadline_t *d)
{
    SET(CR1, STM32_I2C_CR1_START);
    hal_status_t st = wait_sr1(STM32_I2C_SR1_SB, d);
    if (st != HAL_OK) return st;
    WR(DR, addr_rw);
    return wait_sr1(STM32_I2C_SR1_ADDR, d);
}

static hal_status_t i2c_write(void *ctx, uint8_t reg, const uint8_t *data, size_t len, uint32_t timeout_us)
{
    (void)ctx;
    if ((!data && len) || timeout_us == 0u || timeout_us > 100000u) return HAL_E_PARAM;
    const deadline_t d = {stm32_cycles(), timeout_us * CYC_PER_US};
    int idle;
    WAIT_CLEAR(SR2, STM32_I2C_SR2_BUSY, timeout_us, idle);
    if (!idle) return finish(HAL_E_TIMEOUT);
    hal_status_t st = start_addr((uint8_t)(I2C_IMU_ADDR << 1), &d);
    if (st != HAL_OK) return finish(st);
    (void)RD(SR2); /* clears ADDR */
    WR(DR, reg);
    for (size_t k = 0; k < len; k++) {
        st = wait_sr1(STM32_I2C_SR1_TXE, &d);
        if (st != HAL_OK) return finish(st);
        WR(DR, data[k]);
    }
    st = wait_sr1(STM32_I2C_SR1_BTF, &d);
    if (st != HAL_OK) return finish(st);
    SET(CR1, STM32_I2C_CR1_STOP);
    return finish(HAL_OK);
}

static hal_status_t i2c_read(void *ctx, uint8_t reg, uint8_t *data, size_t len, uint32_t timeout_us)
{
    (void)ctx;
    if (!data || len == 0u || len > 255u || timeout_us == 0u || timeout_us > 100000u) return HAL_E_PARAM;
    const deadline_t d = {stm32_cycles(), timeout_us * CYC_PER_US};
    int idle;
    WAIT_CLEAR(SR2, STM32_I2C_SR2_BUSY, timeout_us, idle);
    if (!idle) return finish(HAL_E_TIMEOUT);
    hal_status_t st = start_addr((uint8_t)(I2C_IMU_ADDR << 1), &d);
    if (st != HAL_OK) return finish(st);
    (void)RD(SR2);
    WR(DR, reg);
    st = wait_sr1(STM32_I2C_SR1_BTF, &d);
    if (st != HAL_OK) return finish(st);
    /* repeated START, address + read */
    if (len == 2u)
        SET(CR1, STM32_I2C_CR1_POS | STM32_I2C_CR1_ACK);
    else if (len > 2u)
        SET(CR1, STM32_I2C_CR1_ACK);
    st = start_addr((uint8_t)((I2C_IMU_ADDR << 1) | 1u), &d);
    if (st != HAL_OK) return finish(st);
    if (len == 1u) {
        CLR(CR1, STM32_I2C_CR1_ACK);
        (void)RD(SR2);
        SET(CR1, STM32_I2C_CR1_STOP);
        st = wait_sr1(STM32_I2C_SR1_RXNE, &d);
        if (st != HAL_OK) return finish(st);
        data[0] = (uint8_t)RD(DR);
        return finish(HAL_OK);
    }
    if (len == 2u) {
        CLR(CR1, STM32_I2C_CR1_ACK); /* RM0090: ACK low (POS high) before ADDR is cleared */
        (void)RD(SR2);
        st = wait_sr1(STM32_I2C_SR1_BTF, &d);
        if (st != HAL_OK) return finish(st);
        SET(CR1, STM32_I2C_CR1_STOP);
        data[0] = (uint8_t)RD(DR);
        data[1] = (uint8_t)RD(DR);
        return finish(HAL_OK);
    }
    (void)RD(SR2);
    size_t k = 0;
    while (len - k > 3u) {
        st = wait_sr1(STM32_I2C_SR1_RXNE, &d);
        if (st != HAL_OK) return finish(st);
        data[k++] = (uint8_t)RD(DR);
    }
    st = wait_sr1(STM32_I2C_SR1_BTF, &d); /* N-2 in DR, N-1 in shift register */
    if (st != HAL_OK) return finish(st);
    CLR(CR1, STM32_I2C_CR1_ACK);
    data[k++] = (uint8_t)RD(DR);
    st = wait_sr1(STM32_I2C_SR1_BTF, &d);
    if (st != HAL_OK) return finish(st);
    SET(CR1, STM32_I2C_CR1_STOP);
    data[k++] = (uint8_t)RD(DR);
    st = wait_sr1(STM32_I2C_SR1_RXNE, &d);
    if (st != HAL_OK) return finish(st);
    data[k] = (uint8_t)RD(DR);
    return finish(HAL_OK);
}

static void i2c_delay_us(void *ctx, uint32_t us)
{
    (void)ctx;
    stm32_delay_us(us);
}

const hal_bus_t stm32_hal_i2c_bus = {i2c_read, i2c_write, i2c_delay_us, 0};
