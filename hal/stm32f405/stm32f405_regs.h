/* SPDX-License-Identifier: Apache-2.0 */
/*
 * stm32f405_regs.h — the STM32F405 and Cortex-M4 registers this firmware
 * uses, and nothing else, written from RM0090 rev 19 (STM32F405/415 reference
 * manual) and the ARMv7-M architecture reference manual (Debian ships no
 * CMSIS or ST headers). The only place in the tree with register addresses.
 *
 * Peripheral blocks are structs of volatile uint32_t laid out as in RM0090's
 * register maps; bit names are STM32_<PERIPH>_<REG>_<BIT> masks. Addresses are
 * those of the memory map, RM0090 section 2.3, table 1.
 */
#ifndef UPRIGHT_STM32F405_REGS_H
#define UPRIGHT_STM32F405_REGS_H

#include <stdint.h>

#define STM32_REG volatile uint32_t

/* Multi-bit fields are named by their mask in place (as Zephyr's
 * FIELD_PREP / FIELD_GET); the shift is the mask's lowest set bit, folded
 * at compile time. */
#define STM32_FIELD_LSB(mask)       ((mask) & (~(mask) + 1u))
#define STM32_FIELD_PREP(mask, val) (((uint32_t)(val)*STM32_FIELD_LSB(mask)) & (mask))
#define STM32_FIELD_GET(mask, reg)  (((reg) & (mask)) / STM32_FIELD_LSB(mask))

/* Address of a register block. A host unit test (host_tests/qemu/
 * stm32_regs_test.c) builds the drivers with STM32_REGS_HOST_TEST, which
 * maps every block into RAM so register values can be checked. */
#ifdef STM32_REGS_HOST_TEST
#include <stddef.h>
volatile void *stm32_test_block(uint32_t addr);
/* I2C1 registers go through a bus model in the test (i2c.c RD/WR) */
uint32_t stm32_test_i2c_rd(size_t off);
void stm32_test_i2c_wr(size_t off, uint32_t v);
/* clock.c: WFI and every counter read call these (tick interrupts, RCC) */
void stm32_test_wfi(void);
void stm32_test_hw_poll(void);
#define STM32_ADDR(a) stm32_test_block(a)
#else
#define STM32_ADDR(a) ((volatile void *)(a))
#endif

/* ---- RCC (RM0090 7.3), 0x4002 3800 ---- */
typedef struct {
    STM32_REG CR, PLLCFGR, CFGR, CIR, AHB1RSTR, AHB2RSTR, AHB3RSTR, RES0;
    STM32_REG APB1RSTR, APB2RSTR, RES1[2], AHB1ENR, AHB2ENR, AHB3ENR, RES2;
    STM32_REG APB1ENR, APB2ENR, RES3[2], AHB1LPENR, AHB2LPENR, AHB3LPENR, RES4;
    STM32_REG APB1LPENR, APB2LPENR, RES5[2], BDCR, CSR, RES6[2], SSCGR, PLLI2SCFGR;
} stm32_rcc_t;
#define STM32_RCC                 ((stm32_rcc_t *)STM32_ADDR(0x40023800u))
#define STM32_RCC_CR_HSION        (1u << 0)
#define STM32_RCC_CR_HSIRDY       (1u << 1)
#define STM32_RCC_CR_HSEON        (1u << 16)
#define STM32_RCC_CR_HSERDY       (1u << 17)
#define STM32_RCC_CR_CSSON        (1u << 19)
#define STM32_RCC_CR_PLLON        (1u << 24)
#define STM32_RCC_CR_PLLRDY       (1u << 25)
#define STM32_RCC_PLLCFGR_SRC_HSE (1u << 22)
#define STM32_RCC_CFGR_SW_PLL     2u
#define STM32_RCC_CFGR_SWS_MASK   (3u << 2)
#define STM32_RCC_CFGR_SWS_PLL    (2u << 2)
#define STM32_RCC_CFGR_PPRE1_DIV4 (5u << 10)
#define STM32_RCC_CFGR_PPRE2_DIV2 (4u << 13)
#define STM32_RCC_AHB1ENR_GPIOA   (1u << 0)
#define STM32_RCC_AHB1ENR_GPIOB   (1u << 1)
#define STM32_RCC_AHB1ENR_GPIOC   (1u << 2)
#define STM32_RCC_APB1ENR_TIM2    (1u << 0)
#define STM32_RCC_APB1ENR_I2C1    (1u << 21)
#define STM32_RCC_APB1ENR_CAN1    (1u << 25)
#define STM32_RCC_APB1ENR_PWR     (1u << 28)
#define STM32_RCC_APB1RSTR_I2C1   (1u << 21)
#define STM32_RCC_APB2ENR_TIM1    (1u << 0)
#define STM32_RCC_APB2ENR_SYSCFG  (1u << 14)
#define STM32_RCC_CSR_LSION       (1u << 0)
#define STM32_RCC_CSR_LSIRDY      (1u << 1)
#define STM32_RCC_CSR_RMVF        (1u << 24)
#define STM32_RCC_CSR_IWDGRSTF    (1u << 29)

/* ---- FLASH interface (RM0090 3.9), 0x4002 3C00 ---- */
typedef struct {
    STM32_REG ACR, KEYR, OPTKEYR, SR, CR, OPTCR;
} stm32_flash_t;
#define STM32_FLASH                  ((stm32_flash_t *)STM32_ADDR(0x40023C00u))
#define STM32_FLASH_ACR_LATENCY_5WS  5u
#define STM32_FLASH_ACR_LATENCY_MASK 7u
#define STM32_FLASH_ACR_PRFTEN       (1u << 8)
#define STM32_FLASH_ACR_ICEN         (1u << 9)
#define STM32_FLASH_ACR_DCEN         (1u << 10)
#define STM32_FLASH_ACR_ICRST        (1u << 11)
#define STM32_FLASH_ACR_DCRST        (1u << 12)
/* FLASH_KEYR unlock sequence (RM0090 3.5.1) */
#define STM32_FLASH_KEY1             0x45670123u
#define STM32_FLASH_KEY2             0xCDEF89ABu
/* FLASH_SR (RM0090 3.9.5): EOP, OPERR and the PG*ERR flags are rc_w1 */
#define STM32_FLASH_SR_EOP           (1u << 0)
#define STM32_FLASH_SR_OPERR         (1u << 1)
#define STM32_FLASH_SR_WRPERR        (1u << 4)
#define STM32_FLASH_SR_PGAERR        (1u << 5)
#define STM32_FLASH_SR_PGPERR        (1u << 6)
#define STM32_FLASH_SR_PGSERR        (1u << 7)
#define STM32_FLASH_SR_BSY           (1u << 16)
#define STM32_FLASH_SR_ERRORS \
    (STM32_FLASH_SR_OPERR | STM32_FLASH_SR_WRPERR | STM32_FLASH_SR_PGAERR | STM32_FLASH_SR_PGPERR | \
     STM32_FLASH_SR_PGSERR)
/* FLASH_CR (RM0090 3.9.7) */
#define STM32_FLASH_CR_PG         (1u << 0)
#define STM32_FLASH_CR_SER        (1u << 1)
#define STM32_FLASH_CR_SNB_SHIFT  3u
#define STM32_FLASH_CR_SNB_MASK   (0xFu << 3)
#define STM32_FLASH_CR_SNB(n)     ((uint32_t)(n) << 3)
#define STM32_FLASH_CR_PSIZE_MASK (3u << 8)
#define STM32_FLASH_CR_PSIZE_X32  (2u << 8) /* 32-bit parallelism: VDD 2.7..3.6 V */
#define STM32_FLASH_CR_STRT       (1u << 16)
#define STM32_FLASH_CR_LOCK       (1u << 31)
/* Main memory sectors 10 and 11 (RM0090 3.3, table 5): 128 KB each, the
 * parameter store's copies A and B (the linker script keeps the image out) */
#define STM32_FLASH_SECTOR_A      10u
#define STM32_FLASH_SECTOR_B      11u
#define STM32_FLASH_SECTOR_A_ADDR 0x080C0000u
#define STM32_FLASH_SECTOR_B_ADDR 0x080E0000u
#define STM32_FLASH_SECTOR_BYTES  0x20000u

/* ---- PWR (RM0090 5.4), 0x4000 7000 ---- */
typedef struct {
    STM32_REG CR, CSR;
} stm32_pwr_t;
#define STM32_PWR        ((stm32_pwr_t *)STM32_ADDR(0x40007000u))
#define STM32_PWR_CR_VOS (1u << 14) /* regulator scale 1: needed for 168 MHz */

/* ---- GPIO (RM0090 8.4), port A 0x4002 0000, +0x400 per port ---- */
typedef struct {
    STM32_REG MODER, OTYPER, OSPEEDR, PUPDR, IDR, ODR, BSRR, LCKR, AFR[2];
} stm32_gpio_t;
#define STM32_GPIOA          ((stm32_gpio_t *)STM32_ADDR(0x40020000u))
#define STM32_GPIOB          ((stm32_gpio_t *)STM32_ADDR(0x40020400u))
#define STM32_GPIOC          ((stm32_gpio_t *)STM32_ADDR(0x40020800u))
#define STM32_GPIO_MODE_IN   0u
#define STM32_GPIO_MODE_OUT  1u
#define STM32_GPIO_MODE_AF   2u
#define STM32_GPIO_PULL_NONE 0u
#define STM32_GPIO_PULL_UP   1u
#define STM32_GPIO_PULL_DOWN 2u

/* ---- SYSCFG (RM0090 9.2), 0x4001 3800: EXTI line -> GPIO port ---- */
typedef struct {
    STM32_REG MEMRMP, PMC, EXTICR[4], RES0[2], CMPCR;
} stm32_syscfg_t;
#define STM32_SYSCFG                ((stm32_syscfg_t *)STM32_ADDR(0x40013800u))
/* EXTI line n's port field: 4 bits in EXTICR[n / 4] (9.2.3..9.2.6) */
#define STM32_SYSCFG_EXTICR_LINE(n) (0xFu << (((n)&3u) * 4u))
#define STM32_SYSCFG_EXTICR_PA      0u
#define STM32_SYSCFG_EXTICR_PB      1u
#define STM32_SYSCFG_EXTICR_PC      2u

/* ---- EXTI (RM0090 12.3), 0x4001 3C00: one bit per line in every register ---- */
typedef struct {
    STM32_REG IMR, EMR, RTSR, FTSR, SWIER, PR; /* PR: rc_w1 (write 1 to clear) */
} stm32_exti_t;
#define STM32_EXTI         ((stm32_exti_t *)STM32_ADDR(0x40013C00u))
#define STM32_EXTI_LINE(n) (1u << (n))

/* ---- Timers TIM1 (advanced, RM0090 17.4) and TIM2..5 (18.4) ---- */
typedef struct {
    STM32_REG CR1, CR2, SMCR, DIER, SR, EGR, CCMR1, CCMR2, CCER, CNT, PSC, ARR, RCR;
    STM32_REG CCR1, CCR2, CCR3, CCR4, BDTR, DCR, DMAR, OR;
} stm32_tim_t;
#define STM32_TIM1                ((stm32_tim_t *)STM32_ADDR(0x40010000u))
#define STM32_TIM2                ((stm32_tim_t *)STM32_ADDR(0x40000000u))
#define STM32_TIM_CR1_CEN         (1u << 0)
#define STM32_TIM_CR1_ARPE        (1u << 7)
#define STM32_TIM_CR1_CMS_CENTER1 (1u << 5)
#define STM32_TIM_EGR_UG          (1u << 0)
#define STM32_TIM_SR_BIF          (1u << 7)
#define STM32_TIM_DIER_BIE        (1u << 7)
#define STM32_TIM_CCMR_OC1PE      (1u << 3)
#define STM32_TIM_CCMR_OC1M_PWM1  (6u << 4)
#define STM32_TIM_CCMR_OC2PE      (1u << 11)
#define STM32_TIM_CCMR_OC2M_PWM1  (6u << 12)
#define STM32_TIM_CCER_CC1E       (1u << 0)
#define STM32_TIM_CCER_CC1NE      (1u << 2)
#define STM32_TIM_CCER_CC2E       (1u << 4)
#define STM32_TIM_CCER_CC2NE      (1u << 6)
#define STM32_TIM_BDTR_DTG_MASK   0xFFu
#define STM32_TIM_BDTR_LOCK3      (3u << 8) /* LOCK level 3 (17.4.18) */
#define STM32_TIM_BDTR_OSSI       (1u << 10)
#define STM32_TIM_BDTR_OSSR       (1u << 11)
#define STM32_TIM_BDTR_BKE        (1u << 12)
#define STM32_TIM_BDTR_BKP        (1u << 13)
#define STM32_TIM_BDTR_AOE        (1u << 14)
#define STM32_TIM_BDTR_MOE        (1u << 15)

/* ---- I2C (RM0090 27.6), I2C1 0x4000 5400 ---- */
typedef struct {
    STM32_REG CR1, CR2, OAR1, OAR2, DR, SR1, SR2, CCR, TRISE, FLTR;
} stm32_i2c_t;
#define STM32_I2C1          ((stm32_i2c_t *)STM32_ADDR(0x40005400u))
#define STM32_I2C_CR1_PE    (1u << 0)
#define STM32_I2C_CR1_START (1u << 8)
#define STM32_I2C_CR1_STOP  (1u << 9)
#define STM32_I2C_CR1_ACK   (1u << 10)
#define STM32_I2C_CR1_POS   (1u << 11)
#define STM32_I2C_CR1_SWRST (1u << 15)
#define STM32_I2C_SR1_SB    (1u << 0)
#define STM32_I2C_SR1_ADDR  (1u << 1)
#define STM32_I2C_SR1_BTF   (1u << 2)
#define STM32_I2C_SR1_RXNE  (1u << 6)
#define STM32_I2C_SR1_TXE   (1u << 7)
#define STM32_I2C_SR1_BERR  (1u << 8)
#define STM32_I2C_SR1_ARLO  (1u << 9)
#define STM32_I2C_SR1_AF    (1u << 10)
#define STM32_I2C_SR1_OVR   (1u << 11)
#define STM32_I2C_SR2_BUSY  (1u << 1)
#define STM32_I2C_CCR_FS    (1u << 15)

/* ---- bxCAN (RM0090 32.9), CAN1 0x4000 6400 ---- */
typedef struct {
    STM32_REG TIR, TDTR, TDLR, TDHR;
} stm32_can_tx_t;
typedef struct {
    STM32_REG RIR, RDTR, RDLR, RDHR;
} stm32_can_rx_t;
typedef struct {
    STM32_REG FR1, FR2;
} stm32_can_filter_t;
typedef struct {
    STM32_REG MCR, MSR, TSR, RF0R, RF1R, IER, ESR, BTR;
    STM32_REG RES0[88];
    stm32_can_tx_t TX[3];
    stm32_can_rx_t RX[2];
    STM32_REG RES1[12];
    STM32_REG FMR, FM1R, RES2, FS1R, RES3, FFA1R, RES4, FA1R;
    STM32_REG RES5[8];
    stm32_can_filter_t FB[28];
} stm32_can_t;
#define STM32_CAN1                  ((stm32_can_t *)STM32_ADDR(0x40006400u))
#define STM32_CAN_MCR_INRQ          (1u << 0)
#define STM32_CAN_MCR_SLEEP         (1u << 1)
#define STM32_CAN_MCR_TXFP          (1u << 2)
#define STM32_CAN_MCR_ABOM          (1u << 6)
#define STM32_CAN_MSR_INAK          (1u << 0)
#define STM32_CAN_MSR_SLAK          (1u << 1)
#define STM32_CAN_TSR_TME0          (1u << 26)
#define STM32_CAN_RF0R_FMP0_MASK    3u
#define STM32_CAN_RF0R_FOVR0        (1u << 4)
#define STM32_CAN_RF0R_RFOM0        (1u << 5)
#define STM32_CAN_ESR_EPVF          (1u << 1)
#define STM32_CAN_ESR_BOFF          (1u << 2)
#define STM32_CAN_ESR_LEC_MASK      (7u << 4)
#define STM32_CAN_TIR_TXRQ          (1u << 0)
#define STM32_CAN_TIR_IDE           (1u << 2)
#define STM32_CAN_FMR_FINIT         (1u << 0)
#define STM32_CAN_RF1R_FMP1_MASK    3u
#define STM32_CAN_RF1R_FOVR1        (1u << 4)
#define STM32_CAN_RF1R_RFOM1        (1u << 5)
#define STM32_CAN_RIR_RTR           (1u << 1) /* remote frame (RIR and TIR) */
#define STM32_CAN_RIR_IDE           STM32_CAN_TIR_IDE
#define STM32_CAN_FILTER_BANKS_CAN1 14u /* FMR.CAN2SB at reset: banks 0..13 are CAN1's */
/* 16-bit filter entry (RM0090 32.7.4, Fig. 342): STID[10:0] RTR IDE EXID[17:15];
 * RTR = IDE = 0 matches standard data frames only */
#define STM32_CAN_FILTER16_STD(id)  ((uint32_t)((id)&0x7FFu) << 5)

/* ---- ADC1 (RM0090 13.13), 0x4001 2000; common registers 0x4001 2300 ---- */
typedef struct {
    STM32_REG SR, CR1, CR2, SMPR1, SMPR2, JOFR[4], HTR, LTR, SQR1, SQR2, SQR3, JSQR, JDR[4], DR;
} stm32_adc_t;
#define STM32_ADC1                ((stm32_adc_t *)STM32_ADDR(0x40012000u))
#define STM32_ADC_CCR             (*(STM32_REG *)STM32_ADDR(0x40012304u))
#define STM32_ADC_CCR_ADCPRE_DIV4 (1u << 16)
#define STM32_ADC_SR_EOC          (1u << 1)
#define STM32_ADC_CR2_ADON        (1u << 0)
#define STM32_ADC_CR2_SWSTART     (1u << 30)
#define STM32_RCC_APB2ENR_ADC1    (1u << 8)
#define STM32_GPIO_MODE_ANALOG    3u

/* ---- IWDG (RM0090 21.4), 0x4000 3000 ---- */
typedef struct {
    STM32_REG KR, PR, RLR, SR;
} stm32_iwdg_t;
#define STM32_IWDG            ((stm32_iwdg_t *)STM32_ADDR(0x40003000u))
#define STM32_IWDG_KEY_RELOAD 0xAAAAu
#define STM32_IWDG_KEY_UNLOCK 0x5555u
#define STM32_IWDG_KEY_START  0xCCCCu

/* ---- DBGMCU (RM0090 38.16), 0xE004 2000 ---- */
typedef struct {
    STM32_REG IDCODE, CR, APB1_FZ, APB2_FZ;
} stm32_dbgmcu_t;
#define STM32_DBGMCU              ((stm32_dbgmcu_t *)STM32_ADDR(0xE0042000u))
#define STM32_DBGMCU_APB1_FZ_IWDG (1u << 12)
/* 38.16.5: TIM1 counter stopped and its outputs disabled (as if MOE = 0)
 * while the core is halted */
#define STM32_DBGMCU_APB2_FZ_TIM1 (1u << 0)

/* ---- Cortex-M4 core: DWT, CoreDebug, SysTick, NVIC, SCB (ARMv7-M ARM) ---- */
typedef struct {
    STM32_REG CTRL, CYCCNT;
} stm32_dwt_t;
#define STM32_DWT                ((stm32_dwt_t *)STM32_ADDR(0xE0001000u))
#define STM32_DWT_CTRL_CYCCNTENA (1u << 0)
#define STM32_COREDEBUG_DEMCR    (*(STM32_REG *)STM32_ADDR(0xE000EDFCu))
#define STM32_DEMCR_TRCENA       (1u << 24)

typedef struct {
    STM32_REG CTRL, LOAD, VAL, CALIB;
} stm32_systick_t;
#define STM32_SYSTICK                ((stm32_systick_t *)STM32_ADDR(0xE000E010u))
#define STM32_SYSTICK_CTRL_ENABLE    (1u << 0)
#define STM32_SYSTICK_CTRL_TICKINT   (1u << 1)
#define STM32_SYSTICK_CTRL_CLKSOURCE (1u << 2) /* processor clock */

#define STM32_NVIC_ISER         ((STM32_REG *)STM32_ADDR(0xE000E100u))
#define STM32_NVIC_IPR          ((volatile uint8_t *)STM32_ADDR(0xE000E400u))
#define STM32_SCB_VTOR          (*(STM32_REG *)STM32_ADDR(0xE000ED08u))
#define STM32_SCB_AIRCR         (*(STM32_REG *)STM32_ADDR(0xE000ED0Cu))
#define STM32_SCB_SHPR3         (*(STM32_REG *)STM32_ADDR(0xE000ED20u))
#define STM32_SCB_CPACR         (*(STM32_REG *)STM32_ADDR(0xE000ED88u))
#define STM32_SCB_CFSR          (*(STM32_REG *)STM32_ADDR(0xE000ED28u))
#define STM32_AIRCR_SYSRESETREQ (0x05FA0000u | (1u << 2))
#define STM32_IRQ_TIM1_BRK_TIM9 24u
#define STM32_IRQ_EXTI9_5       23u /* RM0090 table 61 */
#define STM32_IRQ_EXTI15_10     40u
#define STM32_NVIC_PRIO(p)      ((uint8_t)((p) << 4)) /* 4 priority bits, in the byte's top half */

#endif
