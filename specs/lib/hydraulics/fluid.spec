/// The working fluid: HLP mineral oils (ISO VG 10 to 100) with entrained air, after the
/// authors' hydraulic library (`shared/reference/cocovila.md` §1d).
///
/// Every element that needs fluid properties extends `Fluid` and says what its mean pressure
/// `pm` is; the properties are evaluated at the split `pf`, which stands in for `pm` where
/// that makes a loop (the element's own steady state: its pressure drop depends on the
/// viscosity at the mean of the two pressures it sets).
package hydraulics.fluid;

/// The pressure at which an element's fluid properties are evaluated.
class MeanPressure {
    /// the element's mean pressure (gauge)
    var pm: Pa;
}

/// HLP oil at the element's mean pressure.
///
/// Parameters: `grade` (10, 15, 22, 32, 46, 68 or 100; any other value is read as 46),
/// `temp` (°C, -10 to 60; the viscosity is interpolated in its logarithm between the table's
/// 10 °C steps and held beyond the ends), `air` (volume fraction of entrained air, 0 to 0.05),
/// `ka` (polytropic exponent of the air, 1 to 1.4).
/// Computed at `pf`: `nu` (kinematic viscosity), `rho` (density), `beta` (compressibility of
/// oil and air), `beta_f` (of the oil), `beta_a` (of the air).
class Fluid extends MeanPressure {
    /// oil grade (ISO viscosity grade)
    param grade: 1 = 46;
    /// oil temperature
    param temp: degC = 40;
    /// entrained air, volume fraction
    param air: 1 = 0.02;
    /// polytropic exponent of the entrained air
    param ka: 1 = 1;
    /// kinematic viscosity at atmospheric pressure
    param nu0: m2/s = exp(
        if grade == 10 then interp(temp, [-10, 0, 10, 20, 30, 40, 50, 60],
            [-8.622553707074063, -9.721165995742174, -10.177924398237888, -10.819778284410283, -11.107460356862065, -11.512925464970229, -11.80060753742201, -12.129111604394046])
        else
        if grade == 15 then interp(temp, [-10, 0, 10, 20, 30, 40, 50, 60],
            [-7.929406526514119, -9.261633666363734, -9.903487552536129, -10.349774655164548, -10.819778284410283, -11.330603908176274, -11.493122837674049, -11.736069016284437])
        else
        if grade == 22 then interp(temp, [-10, 0, 10, 20, 30, 40, 50, 60],
            [-7.418580902748128, -8.568486485803788, -9.210340371976184, -9.864266839382847, -10.289150033348113, -10.724468104605958, -11.107460356862065, -11.417615285165903])
        else
        if grade == 32 then interp(temp, [-10, 0, 10, 20, 30, 40, 50, 60],
            [-6.907755278982137, -8.047189562170502, -8.622553707074063, -9.315700887634009, -9.883684925239947, -10.349774655164548, -10.724468104605958, -11.107460356862065])
        else
        if grade == 68 then interp(temp, [-10, 0, 10, 20, 30, 40, 50, 60],
            [-5.521460917862246, -6.917805614835639, -7.600902459542082, -8.294049640102028, -9.070578429601024, -9.596002852788168, -10.077840939680906, -10.48330604778907])
        else
        if grade == 100 then interp(temp, [-10, 0, 10, 20, 30, 40, 50, 60],
            [-4.8283137373023015, -6.292569639891903, -7.013115794639964, -7.824046010856292, -8.622553707074063, -9.210340371976184, -9.672375831572742, -10.177924398237888])
        else interp(temp, [-10, 0, 10, 20, 30, 40, 50, 60],
            [-6.214608098422191, -7.469874197135678, -8.2170885989659, -8.804875263868018, -9.433483923290392, -9.986869161475179, -10.41431317630212, -10.819778284410283]));
    /// density at 15 °C
    param rho15: kg/m3 = if grade == 10 then 863 else if grade == 15 then 865 else if grade == 22 then 864 else if grade == 32 then 870
        else if grade == 68 then 877 else if grade == 100 then 881 else 875;
    /// thermal expansion coefficient
    param alpha: 1/K = (4 [1/K] + 0.1 [1/K2] * temp) * 1e-4;
    /// density at the temperature, atmospheric pressure
    param rho0: kg/m3 = rho15 / (1 + alpha * (temp - 15));
    /// bulk modulus of the oil: `B_f + A_f * p`
    param Af: 1 = if grade <= 15 then 12.5 - 0.05 [1/K] * (temp - 20) else 14 - 0.1 [1/K] * (temp - 20);
    param Bf: Pa = if grade <= 15 then (16.5 [Pa] - 0.08 [Pa/K] * (temp - 20)) * 1e8 else (18.4 [Pa] - 0.1 [Pa/K] * (temp - 20)) * 1e8;
    /// viscosity at atmospheric pressure with the air
    param nua: m2/s = nu0 * (1 + 1.5 * air);
    /// the largest relative viscosity rise (the library caps the viscosity at 2.5 * nu0)
    param gmax: 1 = 1.5;

    /// the pressure the properties are evaluated at (iterated to `pm` in a loop)
    split pf: Pa = pm;
    /// positive part of the pressure
    var pp: Pa = max(pf, 0);
    var beta_f: 1/Pa = 1 / (Af * pp + Bf);
    var beta_a: 1/Pa = air * 1e5 [Pa] / (ka * (max(pf, -0.9e5) + 1e5)^2);
    var beta: 1/Pa = beta_f + beta_a;
    var rho: kg/m3 = rho0 * (1 + beta * pp);
    /// relative viscosity rise with pressure, before the cap
    var grow = nua / nu0 * (1 + 3e-8 * pp) - 1;
    /// the rise capped smoothly at `gmax`: grow / (1 + (grow/gmax)^4)^(1/4)
    var nu: m2/s = nu0 * (1 + grow / sqrt(sqrt(1 + (grow / gmax)^4)));
}
