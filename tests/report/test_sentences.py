"""Summary sentences, checked against numbers worked out by hand from the inputs."""

import dataclasses

import numpy as np

from fe_update.report.sentences import identification_summary, parameter_sentence
from tests.report.test_browser import _identification_result


def test_axle_mass_sentence_adds_the_fixed_unsprung_mass():
    """Front axle: sprung 5400 kg + unsprung 600 kg = 6.00 t; std 108 kg / 6000 kg = 1.80 %.
    Rear: no unsprung mass given, 11 000 kg = 11.0 t, 220 / 11 000 = 2.00 %."""
    text = identification_summary(_identification_result())[0]
    assert text.startswith("The truck's front axle carries 6.00 t ± 1.80 % and its rear axle "
                           "11.0 t ± 2.00 %")


def test_axle_mass_sentence_takes_the_identified_axle_mass():
    """With the unsprung masses identified (the smc default), the sentence gives the
    identified axle masses, not the sprung masses: front 6100 kg = 6.10 t, std 61 kg / 6100
    kg = 1.00 %; rear 11 900 kg = 11.9 t, 238 / 11 900 = 2.00 % (reference: the values put
    in, by hand; the sprung masses alone would read 5.40 t and 11.0 t)."""
    names = ("front_sprung_mass_kg", "front_unsprung_mass_kg", "rear_sprung_mass_kg",
             "rear_unsprung_mass_kg", "front_axle_mass_kg", "rear_axle_mass_kg")
    mean = np.array([5400.0, 700.0, 11000.0, 900.0, 6100.0, 11900.0])
    std = np.array([100.0, 50.0, 200.0, 60.0, 61.0, 238.0])
    res = dataclasses.replace(_identification_result(), names=names, aliases=("",) * 6,
                              mean=mean, std=std, ci95=np.vstack([mean - 2 * std,
                                                                  mean + 2 * std]),
                              prior_lower=0.5 * mean, prior_upper=1.5 * mean, fixed={},
                              history_mean=np.tile(mean, (400, 1)),
                              history_std=np.tile(std, (400, 1)))
    text = identification_summary(res)[0]
    assert text.startswith("The truck's front axle carries 6.10 t ± 1.00 % and its rear axle "
                           "11.9 t ± 2.00 % (± one standard deviation; sprung and unsprung "
                           "mass identified, with the weighed axle load as a constraint)")


def test_axle_mass_sentence_with_one_axle_mass_identified_says_how():
    """Front axle mass identified (6100 kg, std 61), rear only its sprung mass (11 000 kg,
    std 220) with its unsprung mass fixed at 900 kg: 6.10 t ± 1.00 %, 11.9 t ± 1.85 % (220 /
    11 900), and the sentence names the fixed unsprung mass (reference: by hand)."""
    names = ("front_axle_mass_kg", "rear_sprung_mass_kg")
    mean, std = np.array([6100.0, 11000.0]), np.array([61.0, 220.0])
    res = dataclasses.replace(_identification_result(), names=names, aliases=("", ""),
                              mean=mean, std=std, ci95=np.vstack([mean - std, mean + std]),
                              prior_lower=0.5 * mean, prior_upper=1.5 * mean,
                              fixed={"rear_unsprung_mass_kg": 900.0},
                              history_mean=np.tile(mean, (400, 1)),
                              history_std=np.tile(std, (400, 1)))
    assert identification_summary(res)[0].startswith(
        "The truck's front axle carries 6.10 t ± 1.00 % and its rear axle 11.9 t ± 1.85 % "
        "(± one standard deviation; sprung mass identified, unsprung mass at its nominal "
        "value)")


def test_parameter_sentence_names_changes_and_unidentifiable_ones():
    rows = [{"key": "deck.E_Pa", "change_pct": -12.0, "identifiable": True,
             "linearised_std_pct": 1.2},
            {"key": "girder.E_Pa", "change_pct": 8.004, "identifiable": True,
             "linearised_std_pct": 0.8},
            {"key": "bearings.vertical_N_m", "change_pct": 0.17, "identifiable": False,
             "linearised_std_pct": 3.6}]
    assert parameter_sentence(rows) == (
        "Deck E was lowered 12.00 % and girder E was raised 8.00 %; bearing vertical stiffness "
        "(raised 0.17 %) is not identifiable from these modes (linearised std 3.60 %).")


def test_choices_name_parameters_in_words_on_the_page():
    """Reference: the parameter words of the report (``parameter_label``) written out by
    hand. A stated choice that names parameters by key (the survey-error note does) reads
    in words; a key inside a longer key is not replaced; other words are left alone."""
    from fe_update.report.sentences import in_words

    names = ("rear_tyre_N_m", "front_suspension_N_m", "front_suspension_damping_Ns_m")
    aliases = ("kt2", "kv1", "cv1")
    text = ("it widens the posterior std by 1.09-2.19 x (most: rear_tyre_N_m), which moved "
            "front_suspension_N_m by 0.44 std; front_suspension_damping_Ns_m is held; "
            "my_rear_tyre_N_m stays")
    assert in_words(text, names, aliases) == (
        "it widens the posterior std by 1.09-2.19 x (most: rear tyre stiffness kt2), which "
        "moved front suspension stiffness kv1 by 0.44 std; front suspension damping cv1 is "
        "held; my_rear_tyre_N_m stays")


def test_residual_sentence_says_pooled_and_gives_the_worst_sensor():
    """Reference: residuals built by hand. Sensor A1 leaves 5 % of its RMS (0.095 against 0.1
    of the same wave), A2 20 % (0.16 against 0.2); pooled over both: sqrt((0.005^2 + 0.04^2)
    / (0.1^2 + 0.2^2)) = 18.03 %. The summary quoted only the pooled figure, beside a verdict that
    quoted the worst sensor, with nothing to say which was which."""
    res = _identification_result()
    wave = res.measured_acc_m_s2[:, :1] / 0.1
    res = dataclasses.replace(res, sensor_ids=("A1", "A2"), noise_std_m_s2=np.array([0.01] * 2),
                              measured_acc_m_s2=np.hstack([0.1 * wave, 0.2 * wave]),
                              predicted_acc_m_s2=np.hstack([0.095 * wave, 0.16 * wave]))
    text = " ".join(identification_summary(res))
    assert ("a residual of 18.03 % of the measured acceleration RMS over the two sensors "
            "together (per sensor at most 20.00 %, at A2)") in text, text
