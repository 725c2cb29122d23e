import pytest

from forcedist import get_model


@pytest.fixture(scope="session")
def index():
    return get_model("awiwi-index")


@pytest.fixture(scope="session")
def thumb():
    return get_model("awiwi-thumb")
