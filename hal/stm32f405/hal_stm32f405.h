/* SPDX-License-Identifier: Apache-2.0 */
/*
 * hal_stm32f405.h — the STM32F405 backend of the HAL (real board, and the
 * QEMU netduinoplus2 emulation build when compiled with UPRIGHT_EMU=1).
 *
 * What it does
 *   Brings the MCU up (clock tree 168 MHz from an 8 MHz HSE, HSI fallback),
 *   and fills a hal_board_t with drivers for the reference wiring in
 *   firmware/stm32f405/board.md:
 *     clock    TIM2 free-running 1 MHz (now_us), SysTick fixed-rate tick,
 *              DWT->CYCCNT cycles (emulation: TIM2 counts instructions)
 *     motor    TIM1 CH1/CH1N + CH2/CH2N complementary centre-aligned PWM,
 *              20 kHz, 500 ns dead time, break input BKIN (PB12, active low)
 *              that clears MOE in hardware, outputs off while a debugger
 *              halts the core; locked anti-phase H-bridge drive
 *              (duty d in -1..1 -> compare (1+d)/2); gate-driver enable PB0;
 *              after a break while enabled, set() returns HAL_E_BUS until
 *              enable() is called again; TIM1 set-up locked (LOCK level 3)
 *     gpio     enable PB0, LED PB1, driver nFAULT PC0, stop button PC1
 *     bus      I2C1 on PB6/PB7, 400 kHz, every wait bounded, bus recovery
 *              (9 SCL pulses + STOP + peripheral reset) after a timeout
 *     can      bxCAN1 on PB8/PB9, 500 kbit/s, ABOM; receives the command ids
 *              given to stm32_can_set_filter only, drops remote frames
 *     watchdog IWDG (LSI 32 kHz), frozen while the core is halted by a debugger
 *     power    supply voltage on ADC1 channel 0 (PA0, 1:21 divider), non-blocking
 *     odometry the wheels' hall sensors, left PC10-PC12, right PC6-PC8: EXTI
 *              both edges timestamped by TIM2 (1 us), direction from the
 *              sequence, speed and ticks by hal/hall/hall_speed.h
 *              (STM32_HALL_CPR edges/rev); handlers at priority 1 (above
 *              SysTick, below the TIM1 break); read() masks interrupts only
 *              for a copy of the estimator
 *     flash    parameter store slots A/B in sectors 10/11 (flash.c), the
 *              first STM32_FLASH_SLOT_BYTES of each 128 KB sector
 *   Emulation build: the IMU source and motor sink are ARM semihosting file
 *   I/O (stm32_sh_*, stm32_emu_*); RCC/PLL set-up, GPIO pads, I2C, CAN and IWDG
 *   are not modelled by QEMU 7.2, so the clock is taken as configured,
 *   inputs read deasserted, CAN, the supply monitor and the odometry are
 *   absent (as in host replay).
 *
 * Units: microseconds, Hz, duty -1..1, volts. Every wait is bounded twice:
 * by DWT cycles (emulation: TIM2 instructions) and by an iteration count,
 * so a stuck counter cannot turn it into a hang. Motors start disabled; any fault handler
 * disables them in hardware (stm32_motor_kill).
 */
#ifndef UPRIGHT_HAL_STM32F405_H
#define UPRIGHT_HAL_STM32F405_H

#include <stdint.h>
#include "hal.h"

#define STM32_SYSCLK_HZ   168000000u
#define STM32_APB1_HZ     42000000u
#define STM32_APB2_HZ     84000000u
#define STM32_PWM_HZ      20000u
#define STM32_DEADTIME_NS 500u
#define STM32_CAN_BITRATE 500000u
#define STM32_I2C_HZ      400000u
/* Hall sensors: edges per wheel revolution (6 per pole pair: a 15-pole-pair
 * hub motor), and the wheels whose forward is the reverse sequence (bit 0
 * left, bit 1 right): wire each motor's halls like its leads, so that a
 * positive duty runs 1-3-2-6-4-5 (or set the bit). */
#ifndef STM32_HALL_CPR
#define STM32_HALL_CPR 90u
#endif
#ifndef STM32_HALL_REVERSE
#define STM32_HALL_REVERSE 0u
#endif
/* Bytes of each store sector used as a hal_flash_t slot (the parameter
 * block is at most ~2 KB). The register-level host test's RAM stand-ins
 * for the sectors are 1 KiB. */
#ifdef STM32_REGS_HOST_TEST
#define STM32_FLASH_SLOT_BYTES 1024u
#else
#define STM32_FLASH_SLOT_BYTES 4096u
#endif

/* Result of stm32_board_init: which parts came up. */
typedef struct stm32_board_info {
    uint8_t hse_ok;    /* 1: PLL on HSE, 0: fell back to HSI (clock still 168 MHz) */
    uint8_t can_ok;    /* bxCAN left initialisation mode */
    uint8_t i2c_ok;    /* I2C1 configured and the bus idle */
    uint8_t wdg_reset; /* the last reset came from the IWDG */
    uint8_t hall_ok;   /* both wheels' hall states valid at start-up (0: a sensor
                           * missing or broken; odometry reads then say HAL_E_RANGE) */
} stm32_board_info_t;

/* Clock, GPIO, TIM1 (motors disabled), TIM2, DWT, I2C1, CAN1, IWDG handle;
 * fills *b (imu left NULL: the caller puts the IMU driver there) and
 * returns the I2C bus for the IMU driver. tick_hz: fixed-rate tick 11..8000
 * (SysTick's 24-bit reload at 168 MHz). */
hal_status_t stm32_board_init(hal_board_t *b, const hal_bus_t **imu_bus, uint32_t tick_hz, stm32_board_info_t *info);

/* Motors off in hardware: TIM1 MOE cleared, gate-driver enable low.
 * Safe to call from any fault handler, any state, any time. */
void stm32_motor_kill(void);

/* Free-running counter: CPU cycles (board, DWT) or instructions (QEMU
 * -icount shift=0, TIM2). Wraps at 2^32. */
uint32_t stm32_cycles(void);

/* Forget ticks that elapsed before the fixed-rate loop starts (start-up
 * takes many tick periods; they are not deadline misses). */
void stm32_tick_sync(void);

/* Bounded busy wait. */
void stm32_delay_us(uint32_t us);

/* I2C1 bus recovery: 9 SCL clocks with SDA released, a STOP, peripheral
 * reset and re-initialisation. HAL_OK when SDA reads high afterwards. */
hal_status_t stm32_i2c_recover(void);

/* ---- emulation only (UPRIGHT_EMU=1): ARM semihosting ---- */
#define STM32_SH_OPEN_R 1                              /* "rb" */
#define STM32_SH_OPEN_W 5                              /* "wb" */
#define STM32_SH_OPEN_A 8                              /* "a": ":tt" opened so is the host's stderr */
int32_t stm32_sh_open(const char *name, int32_t mode); /* handle or -1 */
int32_t stm32_sh_close(int32_t h);
/* returns the number of bytes NOT transferred (0 = all), -1 on error */
int32_t stm32_sh_read(int32_t h, void *buf, uint32_t len);
int32_t stm32_sh_write(int32_t h, const void *buf, uint32_t len);
int32_t stm32_sh_seek(int32_t h, uint32_t pos);    /* 0 on success */
int32_t stm32_sh_flen(int32_t h);                  /* length or -1 */
int32_t stm32_sh_cmdline(char *buf, uint32_t len); /* 0 on success */
void stm32_sh_puts(const char *s);                 /* to host stderr */
void stm32_sh_exit(uint32_t status) __attribute__((noreturn));

/* Emulated IMU source: UPTI file (hal_trace.h). open validates magic,
 * version, count and CRC over the whole file before any record is used:
 * HAL_E_IO (cannot open/read) or HAL_E_RANGE (corrupt), with a message on
 * stderr. read() gives one record per call, HAL_E_EOF at the end. */
hal_status_t stm32_emu_imu_open(const char *path, const hal_imu_t **imu, uint32_t *count);
/* Emulated motor sink: keeps the last command and enable state, counts
 * calls; nothing leaves the MCU (there is no plant in a replay). */
const hal_motor_t *stm32_emu_motor(void);
void stm32_emu_motor_state(float duty[2], int *enabled, uint32_t *n_set);
void stm32_emu_motor_off(void); /* what stm32_motor_kill does to the sink */
/* Result sink: UPTO file; write() appends one record, close() writes the
 * header with count and CRC. HAL_E_IO on any failure. */
hal_status_t stm32_emu_out_open(const char *path);
hal_status_t stm32_emu_out_write(uint32_t t_us, const float q[4], float roll, float pitch, float yaw,
                                 const float bias[3], uint32_t flags);
hal_status_t stm32_emu_out_close(void);

/* ---- backend-internal (used between the files of hal/stm32f405/) ---- */
#ifndef UPRIGHT_EMU
#define UPRIGHT_EMU 0
#endif
/* 1 when (*reg & mask) == want within timeout_us (bounded busy wait). */
int stm32_wait_set(const volatile uint32_t *reg, uint32_t mask, uint32_t want, uint32_t timeout_us);
int stm32_clock_init(void); /* 1 HSE, 0 HSI fallback, -1 PLL failed */
hal_status_t stm32_tick_init(uint32_t tick_hz);
hal_status_t stm32_gpio_init(void);
hal_status_t stm32_motor_init(void);
hal_status_t stm32_i2c_init(void);
hal_status_t stm32_can_init(void);
/* Accept only these standard ids (data frames): ids[0] alone in FIFO 0 (read
 * first: the operator stop), the rest in FIFO 1; n 1..53, ids <= 0x7FF.
 * Until it is called nothing is received. HAL_E_PARAM for a bad list. */
hal_status_t stm32_can_set_filter(const uint16_t *ids, uint32_t n);
/* Remote (RTR) or extended frames received and dropped by recv. */
uint32_t stm32_can_rx_dropped(void);
hal_status_t stm32_power_init(void);
/* Hall inputs, EXTI and the estimators; *states_ok = both states valid now. */
hal_status_t stm32_hall_init(uint8_t *states_ok);
int stm32_iwdg_caused_reset(void);
/* mode/pull: STM32_GPIO_MODE_* / STM32_GPIO_PULL_*, af 0..15 (stm32f405_regs.h) */
void stm32_pin_config(volatile void *port, uint32_t pin, uint32_t mode, uint32_t pull, uint32_t af);
void SysTick_Handler(void); /* interrupt handlers (startup.c vector table) */
void TIM1_BRK_TIM9_IRQHandler(void);
void EXTI9_5_IRQHandler(void);   /* right wheel hall edges */
void EXTI15_10_IRQHandler(void); /* left wheel hall edges */
extern const hal_clock_t stm32_hal_clock;
extern const hal_gpio_t stm32_hal_gpio;
extern const hal_motor_t stm32_hal_motor;
extern const hal_bus_t stm32_hal_i2c_bus;
extern const hal_can_t stm32_hal_can;
extern const hal_watchdog_t stm32_hal_watchdog;
extern const hal_power_t stm32_hal_power;
extern const hal_odometry_t stm32_hal_odometry;
extern const hal_flash_t stm32_hal_flash;

#endif
