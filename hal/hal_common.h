/* hal_common.h - what every HAL header shares.
 *
 * HAL_MUST_CHECK marks a call whose result says whether it worked: a
 * caller that ignores it does not compile (warn_unused_result under
 * -Werror; a cast to void does not silence it with gcc, on purpose). */
#ifndef HAL_COMMON_H
#define HAL_COMMON_H

#define HAL_MUST_CHECK __attribute__((warn_unused_result))

#endif
